#include "ins/csv_fields.h"

#include <sstream>

namespace wheelslam::ins {

std::string TrimBlanks(const std::string& s) {
  size_t a = 0, b = s.size();
  while (a < b && (s[a] == ' ' || s[a] == '\t' || s[a] == '\r')) ++a;
  while (b > a && (s[b - 1] == ' ' || s[b - 1] == '\t' || s[b - 1] == '\r')) --b;
  return s.substr(a, b - a);
}

std::vector<std::string> SplitComma(const std::string& line) {
  std::vector<std::string> fields;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) fields.push_back(TrimBlanks(field));
  if (!line.empty() && line.back() == ',') fields.push_back("");
  return fields;
}

std::vector<std::string> ReadCsvHeader(std::istream& in, long* line_no) {
  std::string line;
  while (std::getline(in, line)) {
    ++*line_no;
    const std::string t = TrimBlanks(line);
    if (t.empty() || t.rfind("sep=", 0) == 0 || t[0] == '#') continue;
    return SplitComma(t);
  }
  return {};
}

}  // namespace wheelslam::ins
