// What the MPPI core (planner/mppi_core.hpp) hands to the interaction stage
// (planner/interaction.hpp) within a cycle: views of its buffers, valid
// until the core's next prepare(). The two stages meet only here and in the
// flow graph that wires them (graph/cycle_graph.hpp).
#pragma once

namespace aimppi::detail {

// Read-only view of the sampled controls and rolled-out states (rows layout
// [k * stride + i], ego-centred frame).
struct SampleView {
  const float *x, *y, *heading, *speed, *steering;  // steps + 1 rows
  const float *accel, *steering_rate;               // steps rows
  int samples, steps, stride;
};

// The chosen sequence's states after MppiCore::finalize() (steps + 1 each, ego-centred).
struct ChosenPath {
  const float *x, *y, *heading;
};

}  // namespace aimppi::detail
