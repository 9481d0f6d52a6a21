// The files of a folder whose names end in a suffix ("*.mat"), sorted by name: the trials of the
// evaluations (eval-broad, eval-replay, eval-mag-cal).
#pragma once

#include <string>
#include <vector>

namespace bracelet::hostsim {

/// The names (without the folder) in `dir` ending in `suffix`, sorted. False with `error`
/// ("cannot open directory DIR") when the folder cannot be read.
bool list_files(const std::string& dir, const std::string& suffix, std::vector<std::string>& names,
                std::string& error);

}  // namespace bracelet::hostsim
