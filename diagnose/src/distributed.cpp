// diagnose's simulations over MPI ranks (distributed.h). Built with MPI when CMake finds it
// (GRAINLAB_DIAGNOSE_WITH_MPI); without it, Session refuses with a clear error and the
// serialisation still works (it is used by the tests either way).
#include "grainlab/diagnose/distributed.h"

#include <chrono>
#include <cstdlib>
#include <deque>
#include <fmt/format.h>
#include <thread>

#include "grainlab/core/error.h"
#include "grainlab/core/json.h"

#ifdef GRAINLAB_DIAGNOSE_WITH_MPI
#include <mpi.h>
#endif

namespace grainlab::diagnose::distributed {

// ---------------------------------------------------------------- wire format (MessagePack)

namespace {
Json tableToJson(const Table& t) {
  Json j = Json::object();
  j["columns"] = t.columns();
  Json cols = Json::array();
  for (std::size_t c = 0; c < t.cols(); ++c) cols.push_back(t.col(c));
  j["data"] = std::move(cols);
  return j;
}
Table tableFromJson(const Json& j) {
  Table t;
  const auto names = j.at("columns").get<std::vector<std::string>>();
  const Json& data = j.at("data");
  for (std::size_t c = 0; c < names.size(); ++c) t.addColumn(names[c], data.at(c).get<std::vector<double>>());
  return t;
}
}  // namespace

std::string packState(const std::string& simulatorName, const ModelState& s) {
  Json j;
  j["simulator"] = simulatorName;
  j["effects"] = s.effects;
  j["params"] = s.params;
  auto bytes = Json::to_msgpack(j);
  return {bytes.begin(), bytes.end()};
}

void unpackState(const std::string& bytes, std::string& simulatorName, ModelState& s) {
  const Json j = Json::from_msgpack(bytes);
  simulatorName = j.at("simulator").get<std::string>();
  s.effects = j.at("effects").get<std::set<std::string>>();
  s.params = j.at("params").get<ParameterVector>();
}

std::string packRecording(const Recording& r) {
  Json j;
  j["dir"] = r.dir;
  j["description"] = r.description;
  const TestSetup& u = r.setup;
  j["setup"] = {{"test", u.test},
                {"shape", u.shape},
                {"radius", u.radius},
                {"height", u.height},
                {"bottomZ", u.bottomZ},
                {"boxMin", {u.boxMin[0], u.boxMin[1], u.boxMin[2]}},
                {"boxMax", {u.boxMax[0], u.boxMax[1], u.boxMax[2]}},
                {"density", u.density},
                {"movingPlaten", u.movingPlaten},
                {"axialStrainRate", u.axialStrainRate},
                {"confiningStress", u.confiningStress},
                {"lateralBoundary", u.lateralBoundary}};
  j["load"] = tableToJson(r.load);
  Json scans = Json::array();
  for (const Scan& s : r.scans) {
    Json js;
    js["file"] = s.file;
    js["axialStrain"] = s.axialStrain;
    js["hasOrientation"] = s.hasOrientation;
    js["hasFractured"] = s.hasFractured;
    std::vector<long> id;
    std::vector<double> v;  // x y z r qw qx qy qz per grain
    std::vector<int> fr;
    for (const ScanGrain& g : s.grains) {
      id.push_back(g.id);
      v.insert(v.end(), {g.x, g.y, g.z, g.radius, g.qw, g.qx, g.qy, g.qz});
      fr.push_back(g.fractured);
    }
    js["id"] = id;
    js["values"] = v;
    js["fractured"] = fr;
    scans.push_back(std::move(js));
  }
  j["scans"] = std::move(scans);
  auto bytes = Json::to_msgpack(j);
  return {bytes.begin(), bytes.end()};
}

Recording unpackRecording(const std::string& bytes) {
  const Json j = Json::from_msgpack(bytes);
  Recording r;
  r.dir = j.at("dir").get<std::string>();
  r.description = j.at("description").get<std::string>();
  const Json& u = j.at("setup");
  TestSetup& t = r.setup;
  t.test = u.at("test").get<std::string>();
  t.shape = u.at("shape").get<std::string>();
  t.radius = u.at("radius").get<double>();
  t.height = u.at("height").get<double>();
  t.bottomZ = u.at("bottomZ").get<double>();
  for (int k = 0; k < 3; ++k) {
    t.boxMin[k] = u.at("boxMin").at(k).get<double>();
    t.boxMax[k] = u.at("boxMax").at(k).get<double>();
  }
  t.density = u.at("density").get<double>();
  t.movingPlaten = u.at("movingPlaten").get<std::string>();
  t.axialStrainRate = u.at("axialStrainRate").get<double>();
  t.confiningStress = u.at("confiningStress").get<double>();
  t.lateralBoundary = u.at("lateralBoundary").get<std::string>();
  r.load = tableFromJson(j.at("load"));
  for (const Json& js : j.at("scans")) {
    Scan s;
    s.file = js.at("file").get<std::string>();
    s.axialStrain = js.at("axialStrain").get<double>();
    s.hasOrientation = js.at("hasOrientation").get<bool>();
    s.hasFractured = js.at("hasFractured").get<bool>();
    const auto id = js.at("id").get<std::vector<long>>();
    const auto v = js.at("values").get<std::vector<double>>();
    const auto fr = js.at("fractured").get<std::vector<int>>();
    if (v.size() != 8 * id.size() || fr.size() != id.size())
      throw Error(ErrorKind::Internal, "MPI: a simulated scan arrived with inconsistent array sizes");
    s.grains.resize(id.size());
    for (std::size_t i = 0; i < id.size(); ++i) {
      ScanGrain& g = s.grains[i];
      const double* p = v.data() + 8 * i;
      g.id = id[i];
      g.x = p[0], g.y = p[1], g.z = p[2], g.radius = p[3], g.qw = p[4], g.qx = p[5], g.qy = p[6], g.qz = p[7];
      g.fractured = fr[i];
    }
    r.scans.push_back(std::move(s));
  }
  return r;
}

// ---------------------------------------------------------------- environment

bool launchedWithSeveralRanks() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_SIZE", "MPI_LOCALNRANKS", "SLURM_NTASKS"}) {
    const char* s = std::getenv(v);
    if (s && std::atoi(s) > 1) return true;
  }
  return false;
}

#ifdef GRAINLAB_DIAGNOSE_WITH_MPI

bool available() { return true; }

namespace {
enum Tag : int { kJob = 1, kResult = 2, kStop = 3 };

/// Receives the next message from `source` (or any) with one of the tags, sleeping between polls
/// (MPI_Recv would spin on a core the simulations need). Returns tag, source and payload.
struct Message {
  int tag = 0, source = 0;
  std::string bytes;
};
Message receive(int source, int tag) {
  MPI_Status st;
  int flag = 0;
  auto nap = std::chrono::microseconds(50);
  for (;;) {
    MPI_Iprobe(source, tag, MPI_COMM_WORLD, &flag, &st);
    if (flag) break;
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(2000));
  }
  int count = 0;
  MPI_Get_count(&st, MPI_BYTE, &count);
  Message m;
  m.tag = st.MPI_TAG;
  m.source = st.MPI_SOURCE;
  m.bytes.resize(static_cast<std::size_t>(count));
  MPI_Recv(m.bytes.data(), count, MPI_BYTE, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
  return m;
}
void send(int dest, int tag, const std::string& bytes) {
  MPI_Send(bytes.data(), static_cast<int>(bytes.size()), MPI_BYTE, dest, tag, MPI_COMM_WORLD);
}
}  // namespace

Session::Session() {
  int provided = 0;
  MPI_Init_thread(nullptr, nullptr, MPI_THREAD_FUNNELED, &provided);
  MPI_Comm_rank(MPI_COMM_WORLD, &mRank);
  MPI_Comm_size(MPI_COMM_WORLD, &mSize);
}
Session::~Session() { MPI_Finalize(); }

Master::Master(const Session& session) : mWorkers(session.size() - 1) {
  if (session.rank() != 0) throw Error(ErrorKind::Internal, "MPI: the master must be rank 0");
  if (mWorkers < 1) throw Error(ErrorKind::Usage, "MPI: diagnose needs at least 2 ranks (rank 0 + workers)");
  setRemoteRunner(this);
}

Master::~Master() {
  setRemoteRunner(nullptr);
  for (int w = 1; w <= mWorkers; ++w) send(w, kStop, {});
}

std::vector<Recording> Master::runBatch(const std::string& simulatorName, const std::vector<ModelState>& states) {
  std::vector<Recording> out(states.size());
  std::deque<std::size_t> queue;
  for (std::size_t i = 0; i < states.size(); ++i) queue.push_back(i);
  std::size_t pending = 0;
  auto dispatch = [&](int w) {
    const std::size_t i = queue.front();
    queue.pop_front();
    Json j;
    j["index"] = i;
    j["state"] = packState(simulatorName, states[i]);
    auto bytes = Json::to_msgpack(j);
    send(w, kJob, std::string(bytes.begin(), bytes.end()));
    ++pending;
  };
  for (int w = 1; w <= mWorkers && !queue.empty(); ++w) dispatch(w);
  std::string firstError;
  int firstKind = static_cast<int>(ErrorKind::Internal);
  while (pending > 0) {
    Message m = receive(MPI_ANY_SOURCE, kResult);
    --pending;
    const Json r = Json::from_msgpack(m.bytes);
    const std::size_t i = r.at("index").get<std::size_t>();
    if (r.at("ok").get<bool>()) {
      out[i] = unpackRecording(r.at("recording").get<std::string>());
    } else if (firstError.empty()) {
      firstError = r.at("error").get<std::string>();
      firstKind = r.at("kind").get<int>();
    }
    if (!queue.empty() && firstError.empty()) dispatch(m.source);
  }
  if (!firstError.empty()) throw Error(static_cast<ErrorKind>(firstKind), firstError);
  return out;
}

void serve(const Session& session, const std::map<std::string, const Simulator*>& simulators) {
  if (session.rank() == 0) throw Error(ErrorKind::Internal, "MPI: rank 0 is the master, not a worker");
  for (;;) {
    Message m = receive(0, MPI_ANY_TAG);
    if (m.tag == kStop) return;
    const Json job = Json::from_msgpack(m.bytes);
    Json reply;
    reply["index"] = job.at("index");
    try {
      std::string name;
      ModelState state;
      unpackState(job.at("state").get<std::string>(), name, state);
      auto it = simulators.find(name);
      if (it == simulators.end() || !it->second)
        throw Error(ErrorKind::Internal, fmt::format("MPI worker {}: no simulator named '{}'", session.rank(), name));
      reply["recording"] = packRecording(it->second->run(state));
      reply["ok"] = true;
    } catch (const Error& e) {
      reply["ok"] = false;
      reply["error"] = e.what();
      reply["kind"] = static_cast<int>(e.kind());
    } catch (const std::exception& e) {
      reply["ok"] = false;
      reply["error"] = fmt::format("MPI worker {}: {}", session.rank(), e.what());
      reply["kind"] = static_cast<int>(ErrorKind::Internal);
    }
    auto bytes = Json::to_msgpack(reply);
    send(0, kResult, std::string(bytes.begin(), bytes.end()));
  }
}

#else  // built without MPI

bool available() { return false; }

Session::Session() {
  throw Error(ErrorKind::Usage,
              "this grainlab was built without MPI (install libopenmpi-dev and rebuild) but was started as one of "
              "several MPI ranks");
}
Session::~Session() = default;
Master::Master(const Session&) : mWorkers(0) {}
Master::~Master() = default;
std::vector<Recording> Master::runBatch(const std::string&, const std::vector<ModelState>&) {
  throw Error(ErrorKind::Usage, "this grainlab was built without MPI");
}
void serve(const Session&, const std::map<std::string, const Simulator*>&) {
  throw Error(ErrorKind::Usage, "this grainlab was built without MPI");
}

#endif

}  // namespace grainlab::diagnose::distributed
