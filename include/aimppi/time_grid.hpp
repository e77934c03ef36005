// The predictor's time grid, on which the interaction-aware methods plan and
// which the model file's tokens are cut to: steps of 0.1 s, five of them to
// a motion token (0.5 s). For those methods PlannerOptions::validate()
// requires mppi.dt = kPredictorDt and mppi.steps a multiple of
// kStepsPerToken. (The Python side's STEPS_PER_TOKEN, python/aimppi/model/
// tokens.py, is checked against this by `aimppi options --json`.)
#pragma once

namespace aimppi {

inline constexpr double kPredictorDt = 0.1;  // s
inline constexpr int kStepsPerToken = 5;

}  // namespace aimppi
