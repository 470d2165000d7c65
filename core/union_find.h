// Disjoint sets over indices 0..n-1, kept as a parent per index (a root is its own parent).
#pragma once
#include <vector>

namespace mugen {

// The root of x's set, halving the path on the way.
template <class Index>
Index findRoot(std::vector<Index>& parent, Index x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

}  // namespace mugen
