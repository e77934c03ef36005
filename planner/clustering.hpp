// k-means over the M sampled control sequences (paper, Remark 2): the
// predictor is conditioned on one representative ego trajectory per
// cluster and its rollouts are shared by the cluster's samples.
//
// Features: each sample's control sequence (accelerations and steering
// rates over the horizon) scaled by the perturbation std of each axis, so
// both axes count alike. Initialisation is deterministic: the first centre
// is sample 0 (the unperturbed warm start), each further centre is the
// sample farthest from the centres chosen so far (ties: lowest index).
// Then Lloyd iterations (assignment ties: lowest cluster). An empty cluster
// keeps its previous centre. The representative of a cluster is its
// medoid: the member nearest to the centre, a real sample whose rollout
// already exists.
//
// Sizes are fixed at setup; cluster() allocates nothing. Not thread-safe.
#pragma once

#include <cstdint>
#include <vector>

namespace aimppi::detail {

class KMeans {
 public:
  void setup(int samples, int dims, int clusters);

  // features(i, d) = rows[d * stride + i] * scale[d / dims_per_scale]; the
  // caller provides the rows and the two scales of the control layout
  // (accel rows then steering-rate rows, `steps` each).
  void cluster(const float* accel_rows, const float* steer_rows, int stride, int steps,
               float accel_scale, float steer_scale, int clusters, int iterations);

  int clusters() const { return active_; }
  int assignment(int i) const { return assign_[i]; }
  int medoid(int c) const { return medoid_[c]; }
  // Members of cluster c in increasing sample index: order()[begin(c)..end(c)).
  const int* order() const { return order_.data(); }
  int begin(int c) const { return offset_[c]; }
  int end(int c) const { return offset_[c + 1]; }
  int size(int c) const { return offset_[c + 1] - offset_[c]; }

 private:
  float distance2(int i, int c) const;

  int samples_ = 0, dims_ = 0, capacity_ = 0, active_ = 0;
  std::vector<float> features_;  // [samples, dims], sample-major
  std::vector<float> centres_;   // [capacity, dims]
  std::vector<float> min_d2_;    // [samples]
  std::vector<float> sums_;      // [capacity, dims]
  std::vector<int> assign_, counts_, medoid_, order_, offset_, fill_;
};

}  // namespace aimppi::detail
