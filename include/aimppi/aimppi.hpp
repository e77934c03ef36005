// Umbrella header of the aimppi public API.
#pragma once

#include "aimppi/dynamics.hpp"
#include "aimppi/options.hpp"
#include "aimppi/plan.hpp"
#include "aimppi/planner.hpp"
#include "aimppi/status.hpp"
#include "aimppi/types.hpp"
#include "aimppi/version.hpp"
