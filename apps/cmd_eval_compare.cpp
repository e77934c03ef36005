// `aimppi eval-compare`: the ablation tables (eval_compare.hpp).
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "eval_compare.hpp"

namespace aimppi::cli {

namespace {

const char* kCompareHelp =
    R"(usage: aimppi eval-compare --rows NAME=DIR[:METHOD],NAME=DIR[:METHOD],... [options]

Puts one method of each `aimppi eval` folder side by side, a row each, in the
evaluation's tables (rates with Wilson 95 % intervals, bootstrap intervals of
the means) with paired tests of the first row against every other on the
common seeds (McNemar, Wilcoxon, Holm; docs/evaluation.md). The folders must
hold the same run set (--set, --base-seed, --runs); each row lists the
settings in which its folder differs from the first row's.
  --rows LIST        rows, the reference first; METHOD defaults to ours
  --scenarios LIST   default adjacent-merge,onramp-merge,left-turn
  --out FILE         also write the tables (markdown) to FILE
  --json             print the summary as JSON instead of the tables
)";

}  // namespace

int eval_compare(const Args& args) {
  if (args.flag("help")) {
    std::cout << kCompareHelp;
    return 0;
  }
  args.reject_unknown({"rows", "scenarios", "out", "json", "help"});
  const std::vector<std::string> specs = args.get_list("rows", {});
  if (specs.size() < 2) throw UsageError{"--rows: give at least two rows (the reference first)"};
  std::vector<CompareRow> rows;
  std::vector<EvalFolder> folders;
  for (const auto& spec : specs) {
    rows.push_back(parse_compare_row(spec));
    folders.push_back(read_eval_folder(rows.back().dir));
  }
  const std::vector<std::string> scenarios =
      args.get_list("scenarios", {"adjacent-merge", "onramp-merge", "left-turn"});
  const nlohmann::json summary = compare_rows(rows, folders, scenarios);
  const std::string text = format_compare(summary);
  if (args.has("out")) {
    std::ofstream f(args.get_string("out", ""));
    f << text;
    if (!f.flush()) throw UsageError{"--out: cannot write " + args.get_string("out", "")};
  }
  if (args.flag("json")) {
    std::cout << summary.dump(2) << "\n";
  } else {
    std::cout << text;
  }
  return summary.value("complete", false) ? 0 : 1;
}

}  // namespace aimppi::cli
