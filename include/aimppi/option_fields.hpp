// The table of the planner's options: one row per field of PlannerOptions
// (name, type, bounds, unit, CLI flag, help). It is the one place where the
// bounds and units are written: the structs' validate() check against it,
// the command line's planner flags and their help are made from it, and so
// is the JSON form of the options (`aimppi options --json` prints it with the
// defaults). The defaults are the member initialisers of the structs
// (aimppi/options.hpp, aimppi/dynamics.hpp) and nothing else.
//
// Names are "group.member" ("mppi.samples"), the top-level method "method".
// Thread-safety: the table is immutable; the functions are pure.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <variant>

#include "aimppi/options.hpp"
#include "aimppi/status.hpp"

namespace aimppi {

enum class FieldType : std::uint8_t {
  kBool,
  kInt,     // int members; bounds are closed
  kUint64,  // the Philox seed; unbounded
  kDouble,
  kChoice,  // an enum, by name (OptionField::choices)
  kText,    // a string (the model path)
};

// A field's value: bool, std::int64_t (kInt), std::uint64_t, double, or
// std::string (kChoice: the choice's name; kText).
using OptionValue = std::variant<bool, std::int64_t, std::uint64_t, double, std::string>;

// A command-line switch that sets a field to a fixed value ("--fp32":
// prediction.precision = float32).
struct OptionSwitch {
  const char* flag;
  const char* value;  // text form, as parse_option() reads it
};

struct OptionField {
  const char* group;   // "mppi", ...; "" for the method
  const char* member;  // "samples"
  FieldType type;
  // kInt / kDouble: the allowed interval; an open end excludes the bound.
  // Unbounded ends are +-infinity. Doubles must also be finite.
  double min, max;
  bool min_open, max_open;
  const char* unit;  // SI unit ("m/s^2"); "1" dimensionless; "" counts, flags, names
  const char* help;  // one line
  const char* flag;  // the short command-line flag taking a value, or nullptr
  std::span<const OptionSwitch> switches;  // command-line switches
  std::span<const char* const> choices;    // kChoice: the names, in enum order
  OptionValue (*get)(const PlannerOptions&);
  void (*set)(PlannerOptions&, const OptionValue&);  // the value has the field's type

  std::string name() const;  // "group.member" or "member"
};

// Every field, grouped in the order of PlannerOptions.
std::span<const OptionField> option_fields();
// The field named `name` ("mppi.samples"), or null.
const OptionField* find_option(std::string_view name);

// Checks `value` against the field's type and bounds (a named Status).
Status check_option(const OptionField& field, const OptionValue& value);
// Sets the field from `value` after check_option().
Status set_option(const OptionField& field, const OptionValue& value, PlannerOptions* options);
// Reads a value of the field's type from text ("512", "0.6", "true",
// "monte_carlo"); for the method also the long names of parse_method().
Status parse_option(const OptionField& field, std::string_view text, OptionValue* out);
// The value as text (what parse_option reads back).
std::string format_option(const OptionValue& value);
// The allowed values as text: "[0.5, 20]", "(0, 1)", ">= 0" for numbers,
// "analytic|monte_carlo" for choices, "" for the rest (what the error
// messages and `aimppi options` say).
std::string option_bounds(const OptionField& field);

// Checks every field of one group of `options` against the table (the
// structs' validate() call this first, then their cross-field checks).
Status check_group(const PlannerOptions& options, std::string_view group);

// The JSON form: {"method": "ours", "mppi": {"samples": 1024, ...}, ...}.
std::string options_to_json(const PlannerOptions& options);
// Reads the JSON form onto `options` (fields not given keep their values);
// an unknown key, a wrong type or a value out of bounds is named. `options`
// is unchanged unless the result is ok.
Status options_from_json(std::string_view json, PlannerOptions* options);
// The table as JSON: {"fields": [{"name", "type", "default", "min", "max",
// "min_open", "max_open", "unit", "help", "flag", "switches", "choices"}],
// "time_grid": {"dt", "steps_per_token"}} with the defaults of a
// default-constructed PlannerOptions.
std::string option_table_json();

}  // namespace aimppi
