#include "io/dir_list.hpp"

#include <dirent.h>

#include <algorithm>

namespace bracelet::hostsim {

bool list_files(const std::string& dir, const std::string& suffix, std::vector<std::string>& names,
                std::string& error) {
  names.clear();
  DIR* d = opendir(dir.c_str());
  if (!d) {
    error = "cannot open directory " + dir;
    return false;
  }
  while (dirent* e = readdir(d)) {
    const std::string n = e->d_name;
    if (n.size() > suffix.size() &&
        n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0) {
      names.push_back(n);
    }
  }
  closedir(d);
  std::sort(names.begin(), names.end());
  return true;
}

}  // namespace bracelet::hostsim
