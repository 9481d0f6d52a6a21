// Placeholder while the foundation lands (replaced in the next commits).
#include <cstdio>
#include "commands.hpp"
namespace bracelet::hostsim {
int cmd_orient(int, char**) { std::fprintf(stderr, "orient: not built yet\n"); return 1; }
int cmd_eval_broad(int, char**) { std::fprintf(stderr, "eval-broad: not built yet\n"); return 1; }
int cmd_synth_orient(int, char**) { std::fprintf(stderr, "synth-orient: not built yet\n"); return 1; }
}  // namespace bracelet::hostsim
