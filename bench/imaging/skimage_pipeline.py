#!/usr/bin/env python3
"""scikit-image reference for bench_imaging: same steps on the same raw float32 volume.
Usage: skimage_pipeline.py RAW N"""
import resource
import sys
import time

import numpy as np
from scipy import ndimage as ndi
from skimage import filters, measure, morphology, segmentation

raw, n = sys.argv[1], int(sys.argv[2])
v = np.fromfile(raw, dtype=np.float32).reshape(n, n, n)
t0 = time.time()
c0 = time.process_time()
t = time.time()
f = ndi.gaussian_filter(v, 1.0)
tf = time.time() - t
t = time.time()
thr = filters.threshold_otsu(f)
m = f > thr
del f
m = ndi.binary_fill_holes(m)
m = morphology.remove_small_objects(m, 30)
tt = time.time() - t
t = time.time()
d = ndi.distance_transform_edt(m)
markers = measure.label(morphology.h_maxima(d, 1.0))
lab = segmentation.watershed(-d, markers, mask=m)
tw = time.time() - t
t = time.time()
props = measure.regionprops_table(lab, properties=("label", "area", "centroid"))
tp = time.time() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0 / 1024.0
print(f"skimage: filter {tf:.2f} s | threshold+holes+specks {tt:.2f} s | EDT+h-maxima+watershed {tw:.2f} s | "
      f"regionprops {tp:.2f} s | total {time.time() - t0:.2f} s wall, {time.process_time() - c0:.2f} s CPU | peak RSS {peak:.2f} GiB | {lab.max()} grains")
