// Fuzzes the provenance JSON beside a results file (grop/results.h: ParseProvenance, what
// ReadProvenance runs) and every consumer of its fields: `grop eval` (CheckProvenanceMatches),
// `grop merge` (MergeShards), `grop report` (reports::LoadInputs), `grop sweep` (PlanSweep) and
// `grop run --resume` (RunPairs), each on a fixed two-pair list and a results file covering it,
// with the fuzz bytes as the provenance.
//
// So that inputs can get past the hash checks, "@SHA@" in the input is replaced by the fixed
// list's sha256 and "@LIST@" by its path (the seed corpus uses both).
#include <fstream>

#include "fuzz_util.h"
#include "grop/eval.h"
#include "grop/files.h"
#include "grop/merge.h"
#include "grop/pair_list.h"
#include "grop/results.h"
#include "grop/runner.h"
#include "reports/inputs.h"
#include "reports/sweep.h"
#include "reports/text.h"

using namespace grop;
namespace fs = std::filesystem;

namespace {

struct Fixture {
  fs::path dir, list_path, csv, sweep_csv;
  PairList list;
  std::string rows;
  reports::SweepSpec sweep;
  RunMethod method;
};

class NeverCalled : public Method {
 public:
  Prediction Predict(const PairInput&) override { fuzz::Bug("a finished run ran a pair"); }
};

const Fixture& Setup() {
  static const Fixture f = [] {
    Fixture x;
    x.dir = fuzz::TempDir();
    x.list.name = "fuzz-list";
    x.list.dataset = {{"kind", "grop-render"}, {"root", "."}};
    x.list.protocol = {{"name", "fuzz"}};
    for (const char* id : {"a", "b"}) {
      Pair p;
      p.id = id;
      p.object = "obj";
      p.reference.image = "ref.png";
      p.query.image = "qry.png";
      p.reference.K << 100, 0, 50, 0, 100, 50, 0, 0, 1;
      p.query.K = p.reference.K;
      p.reference.bbox = p.query.bbox = {10, 10, 50, 50};
      FinalizePair(p);
      x.list.pairs.push_back(p);
    }
    x.list_path = x.dir / "list.json";
    WritePairList(x.list_path, x.list);
    x.list = ReadPairList(x.list_path);
    x.rows = std::string(kResultsHeader) + "\n";
    for (const Pair& p : x.list.pairs) {
      ResultRow r;
      r.pair_id = p.id;
      r.R = Mat3::Identity();
      x.rows += FormatResultRow(r);
    }
    x.csv = x.dir / "run.csv";
    x.sweep.name = "fuzz-sweep";
    x.sweep.out = x.dir / "sweep";
    x.sweep.methods = {{"fuzz", Json::object(), ""}};
    x.sweep.pairs = {x.list_path};
    x.sweep_csv = reports::SweepResultsPath(x.sweep, x.sweep.methods[0], x.list.name);
    fs::create_directories(x.sweep_csv.parent_path());
    x.method.info.name = "fuzz";
    x.method.options = Options("fuzz", {});
    x.method.create = [] { return std::make_unique<NeverCalled>(); };
    return x;
  }();
  return f;
}

std::string Substitute(std::string s, const std::string& from, const std::string& to) {
  for (size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const Fixture& f = Setup();
  std::string text(fuzz::AsText(data, size));
  text = Substitute(Substitute(text, "@SHA@", f.list.sha256), "@LIST@", f.list_path.string());

  Json prov;
  if (!fuzz::ExpectOnly([&] { prov = ParseProvenance(text, "fuzz.json"); }, "fuzz.json")) return 0;
  fuzz::ExpectOnly([&] { CheckProvenanceMatches(prov, f.list, "fuzz.json"); }, "fuzz.json");

  auto lay = [&](const fs::path& csv) {
    WriteFileAtomic(csv, f.rows);
    WriteFileAtomic(ProvenancePath(csv), text);
  };
  lay(f.csv);
  fuzz::ExpectOnly([&] { MergeShards({f.csv}, f.dir / "merged.csv", f.list_path); });
  fuzz::ExpectOnly([&] { MergeShards({f.csv}, f.dir / "merged.csv", std::nullopt); });
  fuzz::ExpectOnly([&] { (void)reports::LoadInputs({f.csv}, {}); });
  fuzz::ExpectOnly([&] { (void)reports::LoadInputs({f.csv}, {f.list_path}); });
  lay(f.sweep_csv);
  fuzz::ExpectOnly([&] { (void)reports::PlanSweep(f.sweep); });
  // Last: a resumed run rewrites the provenance.
  RunOptions o;
  o.out = f.csv;
  o.resume = true;
  fuzz::ExpectOnly([&] { (void)RunPairs(f.list, f.method, o); });
  return 0;
}
