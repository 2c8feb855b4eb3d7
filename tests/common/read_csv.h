// Test helper: a CSV file as rows of fields (the header line skipped).
#pragma once

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace wheelslam::testing {

inline std::vector<std::vector<std::string>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::vector<std::string>> rows;
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream ss(line);
    std::string f;
    while (std::getline(ss, f, ',')) fields.push_back(f);
    rows.push_back(fields);
  }
  return rows;
}

}  // namespace wheelslam::testing
