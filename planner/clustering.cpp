#include "planner/clustering.hpp"

#include <algorithm>
#include <cmath>

namespace aimppi::detail {

void KMeans::setup(int samples, int dims, int clusters) {
  samples_ = samples;
  dims_ = dims;
  capacity_ = clusters;
  features_.assign(static_cast<std::size_t>(samples) * dims, 0.0f);
  dist_.assign(samples, 0.0f);
  centres_.assign(static_cast<std::size_t>(clusters) * dims, 0.0f);
  sums_.assign(static_cast<std::size_t>(clusters) * dims, 0.0f);
  min_d2_.assign(samples, 0.0f);
  assign_.assign(samples, 0);
  counts_.assign(clusters, 0);
  medoid_.assign(clusters, 0);
  order_.assign(samples, 0);
  offset_.assign(clusters + 1, 0);
  fill_.assign(clusters, 0);
}

void KMeans::copy_sample(int i, int c) {
  for (int d = 0; d < dims_; ++d) {
    centres_[static_cast<std::size_t>(c) * dims_ + d] =
        features_[static_cast<std::size_t>(d) * samples_ + i];
  }
}

void KMeans::distances_to(int c) {
  const float* z = &centres_[static_cast<std::size_t>(c) * dims_];
  float* out = dist_.data();
  const int n = samples_;
  std::fill(out, out + n, 0.0f);
  for (int d = 0; d < dims_; ++d) {
    const float zd = z[d];
    const float* f = &features_[static_cast<std::size_t>(d) * n];
    for (int i = 0; i < n; ++i) {
      const float e = f[i] - zd;
      out[i] += e * e;
    }
  }
}

namespace {

// A uniform in [0, 1) from (seed, index): splitmix64's finaliser.
double hashed_uniform(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ull * (index + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

}  // namespace

void KMeans::cluster(int clusters, int iterations, std::uint64_t seed) {
  const int k = std::clamp(clusters, 1, std::min(capacity_, samples_));
  active_ = k;
  // k-means++ from sample 0.
  copy_sample(0, 0);
  distances_to(0);
  std::copy_n(dist_.data(), samples_, min_d2_.data());
  for (int c = 1; c < k; ++c) {
    double total = 0.0;
    for (int i = 0; i < samples_; ++i) total += min_d2_[i];
    // The first sample whose cumulative squared distance exceeds u * total;
    // with every distance 0 (identical samples) the draw is uniform.
    int pick = samples_ - 1;
    if (total > 0.0) {
      const double target = hashed_uniform(seed, static_cast<std::uint64_t>(c)) * total;
      double acc = 0.0;
      for (int i = 0; i < samples_; ++i) {
        acc += min_d2_[i];
        if (acc > target) {
          pick = i;
          break;
        }
      }
    } else {
      pick = static_cast<int>(hashed_uniform(seed, static_cast<std::uint64_t>(c)) * samples_);
    }
    copy_sample(pick, c);
    distances_to(c);
    for (int i = 0; i < samples_; ++i) min_d2_[i] = std::min(min_d2_[i], dist_[i]);
  }
  // Lloyd iterations; the last assignment stands.
  for (int it = 0; it <= iterations; ++it) {
    // Nearest centre, ties to the lowest index.
    distances_to(0);
    for (int i = 0; i < samples_; ++i) {
      assign_[i] = 0;
      min_d2_[i] = dist_[i];
    }
    for (int c = 1; c < k; ++c) {
      distances_to(c);
      for (int i = 0; i < samples_; ++i) {
        if (dist_[i] < min_d2_[i]) {
          min_d2_[i] = dist_[i];
          assign_[i] = c;
        }
      }
    }
    if (it == iterations) break;
    std::fill(sums_.begin(), sums_.begin() + static_cast<std::size_t>(k) * dims_, 0.0f);
    std::fill(counts_.begin(), counts_.begin() + k, 0);
    for (int i = 0; i < samples_; ++i) ++counts_[assign_[i]];
    // Each centre's sum over its members in sample order, per dimension.
    for (int d = 0; d < dims_; ++d) {
      const float* f = &features_[static_cast<std::size_t>(d) * samples_];
      for (int i = 0; i < samples_; ++i)
        sums_[static_cast<std::size_t>(assign_[i]) * dims_ + d] += f[i];
    }
    for (int c = 0; c < k; ++c) {
      if (counts_[c] == 0) continue;  // keeps its centre
      const float inv = 1.0f / static_cast<float>(counts_[c]);
      for (int d = 0; d < dims_; ++d) {
        centres_[static_cast<std::size_t>(c) * dims_ + d] =
            sums_[static_cast<std::size_t>(c) * dims_ + d] * inv;
      }
    }
  }
  // Members in index order, and the medoids.
  std::fill(counts_.begin(), counts_.begin() + k, 0);
  for (int i = 0; i < samples_; ++i) ++counts_[assign_[i]];
  offset_[0] = 0;
  for (int c = 0; c < k; ++c) offset_[c + 1] = offset_[c] + counts_[c];
  for (int c = 0; c < k; ++c) {
    fill_[c] = offset_[c];
    medoid_[c] = -1;
  }
  for (int i = 0; i < samples_; ++i) {
    const int c = assign_[i];
    order_[fill_[c]++] = i;
    if (medoid_[c] < 0 || min_d2_[i] < min_d2_[medoid_[c]]) medoid_[c] = i;
  }
}

}  // namespace aimppi::detail
