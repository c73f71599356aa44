/// @file assignment.h
/// @brief Minimum-cost one-to-one assignment (Kuhn–Munkres / Hungarian algorithm, O(n² m) with
/// potentials, Jonker–Volgenant style shortest augmenting paths), with gating (unassigned rows and
/// columns) through dummy entries.
#pragma once
#include <limits>
#include <vector>

namespace grainlab::fusion {

/// Cost matrix entries >= kForbidden are never assigned.
inline constexpr double kForbidden = std::numeric_limits<double>::infinity();

struct AssignmentResult {
  std::vector<int> rowToCol;  ///< column of each row, -1 when unassigned
  std::vector<int> colToRow;  ///< row of each column, -1 when unassigned
  double totalCost = 0;       ///< sum of the assigned costs (plus unassigned penalties for gated solves)
};

/// Rectangular minimum-cost assignment without gating: every row (if rows <= cols) or every column
/// (if cols < rows) is assigned. cost is row-major rows × cols. Entries may be kForbidden; Value error
/// if no complete assignment avoids them, for NaN costs, or if cost.size() != rows*cols.
AssignmentResult solveAssignment(const std::vector<double>& cost, int rows, int cols);

/// Gated assignment: a row or column may stay unassigned at a cost `unassignedCost` each (> 0), so a
/// pair (i,j) is only chosen when cost(i,j) < 2 × unassignedCost and it lowers the total.
AssignmentResult solveGatedAssignment(const std::vector<double>& cost, int rows, int cols, double unassignedCost);

}  // namespace grainlab::fusion
