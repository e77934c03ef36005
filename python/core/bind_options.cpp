// PlannerOptions <-> Python dicts, through the option table
// (aimppi/option_fields.hpp): no field is named here.
#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "aimppi/option_fields.hpp"
#include "core.hpp"
#include "planner_args.hpp"

namespace aimppi::py_core {

namespace {

// The Python type a field takes, by FieldType (bool, int, uint64, double,
// choice, text): what the TypeError says and option_table() lists.
constexpr const char* kPythonTypes[] = {"bool", "int", "int >= 0", "float", "str", "str"};

const char* type_name(FieldType t) {
  return kPythonTypes[static_cast<int>(t)];
}

[[noreturn]] void wrong_type(const OptionField& f, const py::handle& v) {
  throw py::type_error("option " + f.name() + " must be " + type_name(f.type) + ", got " +
                       std::string(py::str(py::type::of(v).attr("__name__"))));
}

[[noreturn]] void out_of_range(const OptionField& f, const py::handle& v, const std::string& what) {
  throw py::value_error(f.name() + " = " + py_repr(v) + ": must be " + what);
}

OptionValue to_value(const OptionField& f, const py::handle& v) {
  switch (f.type) {
    case FieldType::kBool:
      if (!py::isinstance<py::bool_>(v)) wrong_type(f, v);
      return v.cast<bool>();
    case FieldType::kInt: {
      if (!is_py_integer(v)) wrong_type(f, v);
      long long x = 0;
      if (!py_integer_in(v, INT64_MIN, INT64_MAX, &x)) out_of_range(f, v, "in " + option_bounds(f));
      return static_cast<std::int64_t>(x);
    }
    case FieldType::kUint64: {
      if (!is_py_integer(v)) wrong_type(f, v);
      const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
      const unsigned long long x = PyLong_AsUnsignedLongLong(i.ptr());
      if (PyErr_Occurred()) {
        PyErr_Clear();
        out_of_range(f, v, "an integer in [0, 2^64 - 1]");
      }
      return static_cast<std::uint64_t>(x);
    }
    case FieldType::kDouble: {
      if (!is_py_real(v)) wrong_type(f, v);
      const double x = PyFloat_AsDouble(v.ptr());
      if (PyErr_Occurred()) {
        PyErr_Clear();
        out_of_range(f, v, "a finite number in " + option_bounds(f));
      }
      return x;
    }
    case FieldType::kChoice: {
      if (!py::isinstance<py::str>(v)) wrong_type(f, v);
      OptionValue out;
      if (Status s = parse_option(f, v.cast<std::string>(), &out); !s) {
        throw py::value_error(std::string(s.message()));
      }
      return out;
    }
    case FieldType::kText:
      if (!py::isinstance<py::str>(v)) wrong_type(f, v);
      return v.cast<std::string>();
  }
  wrong_type(f, v);
}

py::object to_python(const OptionValue& v) {
  return std::visit([](const auto& x) -> py::object { return py::cast(x); }, v);
}

bool is_group(const std::string& name) {
  for (const auto& f : option_fields()) {
    if (name == f.group) return true;
  }
  return false;
}

// "method, mppi, sampler, ...": the top level's names, in table order.
std::string top_level_names() {
  std::vector<std::string> names;
  for (const auto& f : option_fields()) {
    const std::string n = *f.group != '\0' ? std::string(f.group) : f.name();
    if (std::find(names.begin(), names.end(), n) == names.end()) names.push_back(n);
  }
  std::string list;
  for (const auto& n : names) {
    if (!list.empty()) list += ", ";
    list += n;
  }
  return list;
}

void apply(const py::dict& d, const std::string& prefix, PlannerOptions* o) {
  for (const auto& item : d) {
    if (!py::isinstance<py::str>(item.first)) {
      throw py::type_error("option names must be str");
    }
    const std::string key = item.first.cast<std::string>();
    const std::string name = prefix.empty() ? key : prefix + "." + key;
    if (prefix.empty() && is_group(key)) {
      if (!py::isinstance<py::dict>(item.second)) {
        throw py::type_error("option group '" + key + "' takes a dict of its fields, got " +
                             std::string(py::str(py::type::of(item.second).attr("__name__"))));
      }
      apply(item.second.cast<py::dict>(), key, o);
      continue;
    }
    const OptionField* f = find_option(name);
    if (f == nullptr) {
      throw py::value_error("unknown option '" + name + "'" +
                            (prefix.empty() ? " (the top level has: " + top_level_names() + ")"
                                            : " (aimppi.option_table() lists the fields)"));
    }
    if (Status s = set_option(*f, to_value(*f, item.second), o); !s) {
      throw py::value_error(std::string(s.message()));
    }
  }
}

}  // namespace

bool is_py_integer(const py::handle& v) {
  if (PyBool_Check(v.ptr())) return false;
  if (PyLong_Check(v.ptr())) return true;
  // A numpy scalar: its dtype says what it is (numpy.bool_ is kind 'b').
  if (py::isinstance<py::array>(v) || !py::hasattr(v, "dtype")) return false;
  const std::string kind = py::str(v.attr("dtype").attr("kind"));
  return kind == "i" || kind == "u";
}

bool is_py_real(const py::handle& v) {
  if (is_py_integer(v) || PyFloat_Check(v.ptr())) return true;
  if (py::isinstance<py::array>(v) || !py::hasattr(v, "dtype")) return false;
  return std::string(py::str(v.attr("dtype").attr("kind"))) == "f";
}

bool py_integer_in(const py::handle& v, long long lo, long long hi, long long* out) {
  const py::object i = py::reinterpret_steal<py::object>(PyNumber_Index(v.ptr()));
  if (!i) {
    PyErr_Clear();
    return false;
  }
  int overflow = 0;
  const long long x = PyLong_AsLongLongAndOverflow(i.ptr(), &overflow);
  if (overflow != 0 || (x == -1 && PyErr_Occurred())) {
    PyErr_Clear();
    return false;
  }
  if (x < lo || x > hi) return false;
  *out = x;
  return true;
}

std::string py_repr(const py::handle& v) {
  return py::repr(v).cast<std::string>();
}

namespace {

// The model the package found (aimppi/paths.py, set at import); empty: the
// aimppi program's search ($AIMPPI_MODEL, the source tree).
std::string& default_model() {
  static std::string path;
  return path;
}

}  // namespace

PlannerOptions options_from_dict(const py::dict& d) {
  PlannerOptions o;
  o.prediction.model_path = default_model().empty() ? cli::default_model_path() : default_model();
  apply(d, "", &o);
  if (Status s = o.validate(); !s) throw py::value_error(std::string(s.message()));
  return o;
}

py::dict options_to_dict(const PlannerOptions& o) {
  py::dict out;
  for (const auto& f : option_fields()) {
    const py::object v = to_python(f.get(o));
    if (*f.group == '\0') {
      out[py::str(f.member)] = v;
      continue;
    }
    const py::str group(f.group);
    if (!out.contains(group)) out[group] = py::dict();
    out[group].cast<py::dict>()[py::str(f.member)] = v;
  }
  return out;
}

std::string options_help() {
  const PlannerOptions defaults;
  std::string out;
  for (const auto& f : option_fields()) {
    std::string line = "  " + f.name() + " = " + format_option(f.get(defaults));
    const std::string bounds = option_bounds(f);
    if (!bounds.empty()) line += "  " + bounds;
    if (*f.unit != '\0' && std::string(f.unit) != "1") line += std::string("  ") + f.unit;
    out += line + "\n      " + f.help + "\n";
  }
  return out;
}

void bind_options(py::module_& m) {
  m.def(
      "options_from_dict", [](const py::dict& d) { return options_to_dict(options_from_dict(d)); },
      py::arg("options"),
      "The complete, checked options: `options` (nested {'mppi': {'samples': 512}} or dotted "
      "{'mppi.samples': 512}) on top of the defaults. ValueError names a field out of its "
      "range or unknown; TypeError a value of the wrong type.");
  m.def(
      "options_to_dict", []() { return options_to_dict(options_from_dict(py::dict())); },
      "The default options of a Planner as a nested dict (the table's defaults, with the "
      "shipped model as prediction.model_path).");
  m.def(
      "_set_default_model", [](const std::string& path) { default_model() = path; },
      py::arg("path"), "The model a Planner gets unless prediction.model_path is given.");
  m.def(
      "option_table",
      []() {
        py::list rows;
        const PlannerOptions defaults;
        for (const auto& f : option_fields()) {
          py::dict r;
          r["name"] = f.name();
          r["type"] = type_name(f.type);
          r["default"] = to_python(f.get(defaults));
          r["bounds"] = option_bounds(f);
          r["unit"] = f.unit;
          r["help"] = f.help;
          py::list choices;
          for (const char* c : f.choices) choices.append(c);
          r["choices"] = choices;
          rows.append(r);
        }
        return rows;
      },
      "Every planner option: name, type, default, bounds (text), unit, help, choices.");
}

}  // namespace aimppi::py_core
