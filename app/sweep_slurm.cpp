// The Slurm scripts of a sweep: sweep.slurm (a job array, one task a run) and beds.slurm (one task
// a bed that is not cached yet, submitted first).
#include "app/sweep.h"

#include <filesystem>
#include <set>
#include <sstream>

#include "app/sweep_detail.h"

namespace fs = std::filesystem;

namespace ss::app {

using namespace sweep_detail;

namespace {

// The lines both array scripts share: one task of cpus_per_task cores each, the limits and extra
// #SBATCH lines of [slurm], then the user's setup lines (module loads and the like).
void slurm_resources_and_setup(std::ostream& o, const SlurmOptions& sl) {
  o << "#SBATCH --ntasks=1\n"
    << "#SBATCH --cpus-per-task=" << sl.cpus_per_task << "\n"
    << "#SBATCH --time=" << sl.time << "\n";
  if (!sl.mem.empty()) o << "#SBATCH --mem=" << sl.mem << "\n";
  if (!sl.partition.empty()) o << "#SBATCH --partition=" << sl.partition << "\n";
  if (!sl.account.empty()) o << "#SBATCH --account=" << sl.account << "\n";
  for (const auto& e : sl.sbatch) o << "#SBATCH " << e << "\n";
  o << "set -euo pipefail\n";
  for (const auto& line : sl.setup) o << line << "\n";
}

}  // namespace

std::string slurm_script(const Sweep& s, const std::string& out_rel) {
  const std::string out = fs::absolute(out_rel).lexically_normal().string();
  const size_t n = s.runs.size();
  std::ostringstream o;
  o << "#!/bin/bash\n"
    << "# sandslider sweep " << s.name << ": " << n << " runs (" << s.points.size() << " points x " << s.seeds.size()
    << " seeds), one Slurm array task per run.\n"
    << "# Written by `sandslider sweep " << s.file << " --out " << out << " --slurm`.\n"
    << "#   submit:            sbatch " << out << "/sweep.slurm\n"
    << "#   then, when done:   " << s.binary << " collect " << out << "\n"
    << "#   (or chained:       sbatch --dependency=afterany:<JOBID> --wrap '" << s.binary << " collect " << out
    << "')\n"
    << "# Task K runs run K of manifest.json into " << out << "/runs/<id>/; a finished run is not run again.\n"
    << "# If beds.slurm exists, submit it first and this one with --dependency=afterok:<its JOBID>.\n";
  if (n > 1001)
    o << "# NOTE: " << n << " tasks exceed Slurm's default MaxArraySize (1001); ask your admins or split the sweep.\n";
  o << "#SBATCH --job-name=" << (s.slurm.job_name.empty() ? "ss-" + s.name : s.slurm.job_name) << "\n"
    << "#SBATCH --array=0-" << (n ? n - 1 : 0);
  if (s.slurm.max_parallel > 0) o << "%" << s.slurm.max_parallel;
  o << "\n"
    << "#SBATCH --output=" << out << "/slurm/%A_%a.out\n";
  slurm_resources_and_setup(o, s.slurm);
  o << "exec " << shell_quote(s.binary) << " sweep " << shell_quote(s.file) << " --out " << shell_quote(out)
    << " --task \"$SLURM_ARRAY_TASK_ID\"";
  if (!s.cache.empty()) o << " --cache " << shell_quote(s.cache);
  o << "\n";
  return o.str();
}

std::string slurm_beds_script(const Sweep& s, const std::string& out_rel) {
  const std::string out = fs::absolute(out_rel).lexically_normal().string();
  std::vector<const SweepRun*> reps;
  std::set<std::string> seen;
  for (const auto& r : s.runs)
    if (!r.bed_file.empty() && !fs::exists(r.bed_file) && seen.insert(r.bed_file).second) reps.push_back(&r);
  if (reps.empty()) return "";
  std::ostringstream o;
  o << "#!/bin/bash\n"
    << "# sandslider sweep " << s.name << ": the " << reps.size() << " beds its runs need, one array task per bed\n"
    << "# (deposited, settled and cached once; a run task whose bed is missing would wait for it).\n"
    << "#   submit first:  jid=$(sbatch --parsable " << out << "/beds.slurm)\n"
    << "#   then:          sbatch --dependency=afterok:$jid " << out << "/sweep.slurm\n"
    << "#SBATCH --job-name=" << (s.slurm.job_name.empty() ? "ss-" + s.name : s.slurm.job_name) << "-beds\n"
    << "#SBATCH --array=0-" << reps.size() - 1 << "\n"
    << "#SBATCH --output=" << out << "/slurm/beds_%A_%a.out\n";
  slurm_resources_and_setup(o, s.slurm);
  o << "case \"$SLURM_ARRAY_TASK_ID\" in\n";
  for (size_t k = 0; k < reps.size(); ++k) {
    const SweepRun& r = *reps[k];
    o << "  " << k << ")  # seed " << r.seed << " -> " << r.bed_file << "\n      exec " << shell_quote(s.binary)
      << " bed " << shell_quote(s.scene) << " --out " << shell_quote(out + "/beds/" + std::to_string(k)) << " -q";
    if (!s.cache.empty()) o << " --cache " << shell_quote(s.cache);
    for (const auto& ov : r.overrides) o << " --set " << shell_quote(ov);
    o << " ;;\n";
  }
  o << "esac\n";
  return o.str();
}

}  // namespace ss::app
