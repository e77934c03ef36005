// The sorted insertion shared by the nearest-neighbour selections (the
// predictor's agent neighbours, predictor.cpp, and the dense kernels' nearest
// map segments, dense_select_impl.hpp). Internal linkage: every translation
// unit, each ISA variant included, keeps its own copy.
#pragma once

#include <cstdint>

namespace aimppi::engine {
namespace {

// Keeps the `cap` smallest d in ascending order, ties to the lower index
// (candidates arrive in increasing index); returns the new count.
inline int insert_nearest(float d, std::int32_t index, int cnt, int cap, float* best_d,
                          std::int32_t* best_i) {
  if (cnt == cap && !(d < best_d[cap - 1])) return cnt;
  int p = cnt < cap ? cnt++ : cap - 1;
  while (p > 0 && d < best_d[p - 1]) {
    best_d[p] = best_d[p - 1];
    best_i[p] = best_i[p - 1];
    --p;
  }
  best_d[p] = d;
  best_i[p] = index;
  return cnt;
}

}  // namespace
}  // namespace aimppi::engine
