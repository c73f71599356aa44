#include "grainlab/fusion/assignment.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "grainlab/core/error.h"

namespace grainlab::fusion {
namespace {

[[noreturn]] void fail(const std::string& what, const std::string& field, const std::string& value,
                       const std::string& expected) {
  throwValue("assignment", field, value, what, expected);
}

// Shortest-augmenting-path Hungarian for n <= m (rows <= cols), 1-based internally.
// Forbidden entries are replaced by a big finite value; the caller checks them afterwards.
std::vector<int> hungarian(const std::vector<double>& a, int n, int m) {
  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> u(n + 1, 0.0), v(m + 1, 0.0), minv(m + 1);
  std::vector<int> p(m + 1, 0), way(m + 1, 0);
  std::vector<char> used(m + 1);
  for (int i = 1; i <= n; ++i) {
    p[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    do {
      used[j0] = 1;
      const int i0 = p[j0];
      double delta = inf;
      int j1 = 0;
      for (int j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur = a[static_cast<std::size_t>(i0 - 1) * m + (j - 1)] - u[i0] - v[j];
        if (cur < minv[j]) { minv[j] = cur; way[j] = j0; }
        if (minv[j] < delta) { delta = minv[j]; j1 = j; }
      }
      for (int j = 0; j <= m; ++j) {
        if (used[j]) { u[p[j]] += delta; v[j] -= delta; }
        else minv[j] -= delta;
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const int j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  std::vector<int> rowToCol(n, -1);
  for (int j = 1; j <= m; ++j)
    if (p[j] != 0) rowToCol[p[j] - 1] = j - 1;
  return rowToCol;
}

}  // namespace

AssignmentResult solveAssignment(const std::vector<double>& cost, int rows, int cols) {
  if (rows < 0 || cols < 0 || cost.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols))
    fail("assignment cost matrix size does not match rows x cols", "cost", std::to_string(cost.size()),
               std::to_string(rows) + " x " + std::to_string(cols));
  AssignmentResult r;
  r.rowToCol.assign(rows, -1);
  r.colToRow.assign(cols, -1);
  if (rows == 0 || cols == 0) return r;
  double maxFinite = 0;
  for (double c : cost) {
    if (std::isnan(c)) fail("assignment cost is NaN", "cost", "nan", "a number or +inf");
    if (std::isfinite(c)) maxFinite = std::max(maxFinite, std::abs(c));
  }
  // Forbidden entries: a value larger than any complete finite assignment.
  const double big = (maxFinite + 1.0) * (std::max(rows, cols) + 1) * 4.0;
  const bool transpose = rows > cols;
  const int n = transpose ? cols : rows, m = transpose ? rows : cols;
  std::vector<double> a(static_cast<std::size_t>(n) * m);
  for (int i = 0; i < rows; ++i)
    for (int j = 0; j < cols; ++j) {
      double c = cost[static_cast<std::size_t>(i) * cols + j];
      if (!std::isfinite(c)) c = big;
      if (transpose) a[static_cast<std::size_t>(j) * m + i] = c;
      else a[static_cast<std::size_t>(i) * m + j] = c;
    }
  const std::vector<int> match = hungarian(a, n, m);
  for (int k = 0; k < n; ++k) {
    const int i = transpose ? match[k] : k, j = transpose ? k : match[k];
    const double c = cost[static_cast<std::size_t>(i) * cols + j];
    if (!std::isfinite(c))
      fail("no complete assignment avoids the forbidden entries", "cost", "row " + std::to_string(i),
                 "a feasible cost matrix");
    r.rowToCol[i] = j;
    r.colToRow[j] = i;
    r.totalCost += c;
  }
  return r;
}

AssignmentResult solveGatedAssignment(const std::vector<double>& cost, int rows, int cols, double unassignedCost) {
  if (!(unassignedCost > 0) || !std::isfinite(unassignedCost))
    fail("unassigned cost must be positive and finite", "unassignedCost", std::to_string(unassignedCost), "> 0");
  if (rows < 0 || cols < 0 || cost.size() != static_cast<std::size_t>(rows) * static_cast<std::size_t>(cols))
    fail("assignment cost matrix size does not match rows x cols", "cost", std::to_string(cost.size()),
               std::to_string(rows) + " x " + std::to_string(cols));
  // (rows+cols) square: [C  D_r; D_c  0] with D_r, D_c diagonal unassigned costs (off-diagonal forbidden).
  const int N = rows + cols;
  std::vector<double> big(static_cast<std::size_t>(N) * N, kForbidden);
  for (int i = 0; i < rows; ++i) {
    for (int j = 0; j < cols; ++j) {
      const double c = cost[static_cast<std::size_t>(i) * cols + j];
      if (std::isnan(c)) fail("assignment cost is NaN", "cost", "nan", "a number or +inf");
      big[static_cast<std::size_t>(i) * N + j] = c < 2 * unassignedCost ? c : kForbidden;
    }
    big[static_cast<std::size_t>(i) * N + cols + i] = unassignedCost;
  }
  for (int j = 0; j < cols; ++j) {
    big[static_cast<std::size_t>(rows + j) * N + j] = unassignedCost;
    for (int k = 0; k < rows; ++k) big[static_cast<std::size_t>(rows + j) * N + cols + k] = 0.0;
  }
  const AssignmentResult full = solveAssignment(big, N, N);
  AssignmentResult r;
  r.rowToCol.assign(rows, -1);
  r.colToRow.assign(cols, -1);
  r.totalCost = full.totalCost;
  for (int i = 0; i < rows; ++i) {
    const int j = full.rowToCol[i];
    if (j < cols) { r.rowToCol[i] = j; r.colToRow[j] = i; }
  }
  return r;
}

}  // namespace grainlab::fusion
