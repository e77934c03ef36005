// k-means over the M sampled ego trajectories (paper, Remark 2): the
// predictor is conditioned on one representative ego trajectory per
// cluster and its rollouts are shared by the cluster's samples.
//
// Features are the caller's (the planner uses each sample's box-centre
// positions at the token boundaries, in metres: what the predictor is
// conditioned on). Clustering the raw control sequences instead (2T = 80
// dimensions of independent noise) made every sample nearly equidistant
// from every other: a farthest-point start then seeded C - 1 lone outliers
// and one cluster held ~99 % of the samples.
//
// Initialisation is deterministic and seeded (k-means++): the first centre
// is sample 0 (the unperturbed warm start), each further centre is drawn
// with probability proportional to the squared distance to the nearest
// centre chosen so far, from a uniform that is a hash of (seed, centre).
// Then Lloyd iterations (assignment ties: lowest cluster). An empty cluster
// keeps its previous centre. The representative of a cluster is its
// medoid: the member nearest to the centre, a real sample whose rollout
// already exists.
//
// Sizes are fixed at setup; cluster() allocates nothing. Not thread-safe.
// Serial: at the planner's sizes (1024 samples, 16 dimensions, 8 centres,
// 4 iterations) the whole clustering takes about 0.1 ms, less than what
// splitting it over the flow graph would cost.
#pragma once

#include <cstdint>
#include <vector>

namespace aimppi::detail {

class KMeans {
 public:
  void setup(int samples, int dims, int clusters);

  // The feature matrix to fill before cluster(): [dims][samples], one row
  // per dimension (so that the distances vectorise over the samples).
  float* features() { return features_.data(); }
  void cluster(int clusters, int iterations, std::uint64_t seed);

  int clusters() const { return active_; }
  int assignment(int i) const { return assign_[i]; }
  int medoid(int c) const { return medoid_[c]; }
  // Members of cluster c in increasing sample index: order()[begin(c)..end(c)).
  const int* order() const { return order_.data(); }
  int begin(int c) const { return offset_[c]; }
  int end(int c) const { return offset_[c + 1]; }
  int size(int c) const { return offset_[c + 1] - offset_[c]; }

 private:
  // dist_[i] = squared distance of every sample i to centre c, summed over
  // the dimensions in order (as a per-sample loop would), with the loop
  // over samples innermost (vectorised).
  void distances_to(int c);
  void copy_sample(int i, int c);  // sample i's features as centre c

  int samples_ = 0, dims_ = 0, capacity_ = 0, active_ = 0;
  std::vector<float> features_;  // [dims, samples], dimension-major
  std::vector<float> centres_;   // [capacity, dims]
  std::vector<float> dist_;      // [samples]
  std::vector<float> min_d2_;    // [samples]
  std::vector<float> sums_;      // [capacity, dims]
  std::vector<int> assign_, counts_, medoid_, order_, offset_, fill_;
};

}  // namespace aimppi::detail
