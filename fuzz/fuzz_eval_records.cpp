// libFuzzer entry point of the `aimppi eval` record reader (resume): any
// runs.jsonl text is split into valid records and named drops; every record
// kept passes the record check again and has a unique key.
#include <cstddef>
#include <cstdint>
#include <set>
#include <string_view>

#include "eval_records.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace aimppi::cli;
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  const RecordScan scan = scan_records(text, "00000000000000aa", 1000);
  std::set<std::string> keys;
  for (const auto& r : scan.records) {
    if (!check_record(r, 1000).empty()) __builtin_trap();
    const auto key = record_key(r["scenario"].get<std::string>(), r["method"].get<std::string>(),
                                r["seed"].get<std::uint64_t>());
    if (!keys.insert(key).second) __builtin_trap();
  }
  for (const auto& d : scan.dropped) {
    if (d.reason.empty() || d.line == 0) __builtin_trap();
  }
  return 0;
}
