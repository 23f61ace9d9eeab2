#pragma once
// Case file (TOML) -> Case, and back. Every key and its range: docs/CASES.md.
#include <string>
#include <vector>

#include "topple/config/case.h"

namespace topple {

/// Reads the case file at path, applies overrides ("key.path=value", from --set; the value is read as
/// a TOML value, and as a string when it is not one), fills defaults, validates every key, loads the
/// particle CSV when particles.source = "csv", and returns the case. Any problem, malformed TOML
/// included, throws InputError naming file, line and key; nothing else escapes.
/// What the case is read for: a new run (everything, the particle CSV included), or resuming a run
/// (the balls come from the checkpoint: the CSV is not read, and may be gone).
enum class CaseUse { run, resume };
Case load_case(const std::string& path, const std::vector<std::string>& overrides = {}, CaseUse use = CaseUse::run);

/// The case as TOML text with every default written out (what `topple check` prints and a run keeps as
/// case.resolved.toml). load_case of this text gives the same case. The particle CSV is referred to by
/// its resolved absolute path, so the text can be loaded from any folder; generated particles are
/// given by their generator settings (the generator is seeded).
std::string resolved_toml(const Case& c);

/// Reads and validates a sweep file (TOML with a [sweep] table; docs/CASES.md "Sweeps"). Throws InputError
/// naming file, line and key. Every point's case is loaded (with its overrides) before anything runs,
/// so a bad value is refused first.
SweepSpec load_sweep(const std::string& path);

/// The points of a sweep in order: for each combination (crossed: the last key fastest; zipped: the k-th
/// values together), its seeds. `base_seed` is the case's run.seed.
std::vector<SweepPoint> sweep_points(const SweepSpec& spec, uint64_t base_seed);

}  // namespace topple
