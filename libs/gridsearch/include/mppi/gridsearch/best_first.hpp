// mppi/gridsearch/best_first.hpp - the search machinery of the grid planners:
// A* and Theta* (any-angle: a node's parent may be any earlier node in line of
// sight) over nodes numbered 0..n-1, with an indexed binary heap, per-node
// records stamped with a search generation (a new search clears nothing), an
// expansion budget per search, and a search that can be run in slices (the
// 3D guidance planner spreads one search over several control cycles).
//
// The graph is a template argument with these members (all const):
//   int successor_count()                  fan-out of every node (8 in 2D, 26 in 3D)
//   int successor(int s, int k)            k-th neighbour of s, or -1 (off the grid)
//   double move_cost(int s, int k, int n)  cost of the move s -> n (its k-th neighbour), < 0: not allowed
//   double heuristic(int n)                admissible estimate of the cost from n to the goal
//   double straight_length(int a, int b)   Theta*: a lower bound of line_cost(a, b)
//   double line_cost(int a, int b)         Theta*: cost of the straight move a -> b, < 0: not allowed
// Users: libs/costmap2d's GridPlanner (2D costmaps) and the `guidance`
// reference provider (3D voxel grids). Header-only; buffers are sized on
// the first search of a node count and reused (no allocation afterwards).
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

namespace mppi {
namespace gridsearch {

enum class Mode { kAStar, kThetaStar };

/// Where a search stands: still running (run() again), the goal was reached,
/// every reachable node was expanded without reaching it, or the budget ran out.
enum class Status { kIdle, kRunning, kFound, kUnreachable, kBudget };

class BestFirstSearch {
 public:
  /// Starts a search from `start` to `goal` over `node_count` nodes; at most
  /// `budget` expansions in all (0: node_count). `h_start`: the heuristic at start.
  void begin(std::size_t node_count, int start, int goal, double h_start, std::size_t budget, Mode mode) {
    if (nodes_.size() != node_count) {
      nodes_.assign(node_count, Node{0.0, -1, -1, 0u, 0u});
      heap_.clear();
      heap_.reserve(node_count);
      generation_ = 0;
    }
    if (++generation_ == 0) {
      for (Node& nd : nodes_) nd.stamp = 0u;
      generation_ = 1;
    }
    heap_.clear();
    start_ = start;
    goal_ = goal;
    mode_ = mode;
    budget_ = budget > 0 ? budget : node_count;
    expansions_ = 0;
    touch(start).g = 0.0;
    nodes_[static_cast<std::size_t>(start)].parent = start;
    push_or_decrease(start, h_start);
    status_ = Status::kRunning;
  }

  /// Expands at most `slice` more nodes (0: no limit but the budget). Returns
  /// kRunning when the slice ended first; the search goes on at the next call.
  template <class G>
  Status run(const G& graph, std::size_t slice = 0) {
    if (status_ != Status::kRunning) return status_;
    const bool theta = mode_ == Mode::kThetaStar;
    const int fan = graph.successor_count();
    std::size_t done = 0;
    while (!heap_.empty()) {
      const int s = heap_[0].node;
      if (s == goal_) return status_ = Status::kFound;
      if (expansions_ >= budget_) return status_ = Status::kBudget;
      if (slice > 0 && done >= slice) return Status::kRunning;
      pop();
      nodes_[static_cast<std::size_t>(s)].closed = 1;
      ++expansions_;
      ++done;
      const int ps = nodes_[static_cast<std::size_t>(s)].parent;
      const double gs = nodes_[static_cast<std::size_t>(s)].g;
      for (int k = 0; k < fan; ++k) {
        const int n = graph.successor(s, k);
        if (n < 0) continue;
        Node& nn = touch(n);
        if (nn.closed) continue;
        const double c = graph.move_cost(s, k, n);
        if (c < 0.0) continue;
        double g = gs + c;
        int parent = s;
        // Theta*: straight from s's parent, when that can beat the best known cost.
        if (theta && ps != s) {
          const double gp = nodes_[static_cast<std::size_t>(ps)].g;
          if (gp + graph.straight_length(ps, n) < std::min(g, nn.g)) {
            const double lc = graph.line_cost(ps, n);
            if (lc >= 0.0 && gp + lc < g) {
              g = gp + lc;
              parent = ps;
            }
          }
        }
        if (g < nn.g) {
          nn.g = g;
          nn.parent = parent;
          push_or_decrease(n, g + graph.heuristic(n));
        }
      }
    }
    return status_ = Status::kUnreachable;
  }

  Status status() const { return status_; }
  std::size_t expansions() const { return expansions_; }
  std::size_t budget() const { return budget_; }
  int start() const { return start_; }
  int goal() const { return goal_; }
  /// Cost from the start to n found so far (infinity: not reached).
  double cost_to(int n) const {
    const Node& nd = nodes_[static_cast<std::size_t>(n)];
    return nd.stamp == generation_ ? nd.g : std::numeric_limits<double>::infinity();
  }
  /// After kFound: the nodes from start to goal (replaces *out's contents).
  void path(std::vector<int>* out) const {
    out->clear();
    if (status_ != Status::kFound) return;
    for (int n = goal_;; n = nodes_[static_cast<std::size_t>(n)].parent) {
      out->push_back(n);
      if (n == start_) break;
    }
    std::reverse(out->begin(), out->end());
  }

 private:
  struct Node {
    double g;
    int parent;
    int heap_pos;  // -1: not in the heap
    std::uint32_t stamp;
    std::uint32_t closed;
  };
  struct HeapEntry {
    double f;
    int node;
  };
  Node& touch(int n) {
    Node& nd = nodes_[static_cast<std::size_t>(n)];
    if (nd.stamp != generation_) nd = Node{std::numeric_limits<double>::infinity(), -1, -1, generation_, 0u};
    return nd;
  }
  void sift_up(std::size_t i) {
    const HeapEntry e = heap_[i];
    while (i > 0) {
      const std::size_t parent = (i - 1) / 2;
      if (heap_[parent].f <= e.f) break;
      heap_[i] = heap_[parent];
      nodes_[static_cast<std::size_t>(heap_[i].node)].heap_pos = static_cast<int>(i);
      i = parent;
    }
    heap_[i] = e;
    nodes_[static_cast<std::size_t>(e.node)].heap_pos = static_cast<int>(i);
  }
  void sift_down(std::size_t i) {
    const std::size_t n = heap_.size();
    const HeapEntry e = heap_[i];
    while (true) {
      std::size_t c = 2 * i + 1;
      if (c >= n) break;
      if (c + 1 < n && heap_[c + 1].f < heap_[c].f) ++c;
      if (e.f <= heap_[c].f) break;
      heap_[i] = heap_[c];
      nodes_[static_cast<std::size_t>(heap_[i].node)].heap_pos = static_cast<int>(i);
      i = c;
    }
    heap_[i] = e;
    nodes_[static_cast<std::size_t>(e.node)].heap_pos = static_cast<int>(i);
  }
  void push_or_decrease(int node, double f) {
    const int pos = nodes_[static_cast<std::size_t>(node)].heap_pos;
    if (pos < 0) {
      heap_.push_back({f, node});
      sift_up(heap_.size() - 1);
    } else {
      heap_[static_cast<std::size_t>(pos)].f = f;  // f only decreases
      sift_up(static_cast<std::size_t>(pos));
    }
  }
  void pop() {
    const int top = heap_[0].node;
    nodes_[static_cast<std::size_t>(top)].heap_pos = -1;
    const HeapEntry last = heap_.back();
    heap_.pop_back();
    if (!heap_.empty()) {
      heap_[0] = last;
      nodes_[static_cast<std::size_t>(last.node)].heap_pos = 0;
      sift_down(0);
    }
  }

  std::vector<Node> nodes_;
  std::vector<HeapEntry> heap_;
  std::uint32_t generation_ = 0;
  int start_ = 0, goal_ = 0;
  Mode mode_ = Mode::kAStar;
  std::size_t budget_ = 0, expansions_ = 0;
  Status status_ = Status::kIdle;
};

}  // namespace gridsearch
}  // namespace mppi
