#include "common/geo_export.h"

#include <algorithm>
#include <cctype>
#include <cmath>

#include "common/angles.h"

namespace wheelslam::common {
namespace {

std::string XmlEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default:
        // Control bytes are not allowed in XML 1.0 (names here are ours; paths may carry them).
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n') {
          out += '?';
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string JsonEscape(const std::string& text) {
  std::string out;
  for (char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      out += Format("\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
    } else {
      out += c;
    }
  }
  return out;
}

// "lon,lat,h" (KML) or "[lon,lat,h]" (GeoJSON).
void AppendLonLat(std::string* out, const Geodetic& g, bool json) {
  if (json) *out += '[';
  AppendFixed(out, g.longitude_deg, 9);
  *out += ',';
  AppendFixed(out, g.latitude_deg, 9);
  *out += ',';
  AppendFixed(out, g.height_m, 3);
  if (json) *out += ']';
}

// The corners of a cell, counter-clockwise seen from above (RFC 7946's exterior ring), closed.
std::vector<Geodetic> CellRing(const LocalTangentPlane& plane, const GeoCell& c) {
  const double h = 0.5 * c.size_m;
  const double corners[5][2] = {{-h, -h}, {-h, h}, {h, h}, {h, -h}, {-h, -h}};  // (north, east)
  std::vector<Geodetic> ring;
  for (const auto& k : corners) ring.push_back(plane.FromLocal(c.center_north + k[0], c.center_east + k[1]));
  return ring;
}

// An XML ID (an NCName) from a track name: letters, digits, '_', '-' and '.' kept.
std::string StyleId(const std::string& name) {
  std::string id = "track_";
  for (char c : name) id += std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '.' ? c : '_';
  return id;
}

// KML colours are aabbggrr.
std::string KmlColor(const std::string& rgb, const char* alpha) {
  return std::string(alpha) + rgb.substr(4, 2) + rgb.substr(2, 2) + rgb.substr(0, 2);
}

constexpr int kBankBins = 21;  // KML styles: one per colour step, the middle one level

int BankBin(double bank, double limit) {
  const double u = std::clamp(bank / limit, -1.0, 1.0);
  return static_cast<int>(std::lround((u + 1.0) * 0.5 * (kBankBins - 1)));
}

double BinBank(int bin, double limit) { return (2.0 * bin / (kBankBins - 1) - 1.0) * limit; }

}  // namespace

double BankColorLimit(const std::vector<GeoCell>& cells) {
  std::vector<double> magnitudes;
  magnitudes.reserve(cells.size());
  for (const GeoCell& c : cells) magnitudes.push_back(std::abs(c.bank_rad));
  double limit = DegToRad(0.5);
  if (!magnitudes.empty()) {
    const size_t k = static_cast<size_t>(0.98 * static_cast<double>(magnitudes.size() - 1));
    std::nth_element(magnitudes.begin(), magnitudes.begin() + static_cast<long>(k), magnitudes.end());
    limit = std::max(limit, magnitudes[k]);
  }
  return limit;
}

std::string BankColorRgb(double bank_rad, double limit_rad) {
  // Diverging blue - white - red (ColorBrewer RdBu ends: 2166ac and b2182b).
  const double u = std::clamp(bank_rad / limit_rad, -1.0, 1.0);
  const int end[3] = {u < 0 ? 0x21 : 0xb2, u < 0 ? 0x66 : 0x18, u < 0 ? 0xac : 0x2b};
  const double a = std::abs(u);
  int rgb[3];
  for (int k = 0; k < 3; ++k) rgb[k] = static_cast<int>(std::lround(255.0 + a * (end[k] - 255.0)));
  return Format("%02x%02x%02x", rgb[0], rgb[1], rgb[2]);
}

std::string KmlDocument(const std::string& title, const GeoOrigin& origin,
                        const std::vector<GeoTrack>& tracks, const std::vector<GeoCell>& cells) {
  const LocalTangentPlane plane(origin);
  std::string out =
      "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n"
      "<kml xmlns=\"http://www.opengis.net/kml/2.2\">\n<Document>\n<name>" + XmlEscape(title) +
      "</name>\n" +
      Format("<description>wheelslam local frame at latitude %.9f, longitude %.9f, height %.3f m, "
             "local north at %.6f deg from true north</description>\n",
             origin.latitude_deg, origin.longitude_deg, origin.height_m, origin.heading_deg);
  for (const GeoTrack& t : tracks) {
    out += "<Style id=\"" + StyleId(t.name) + "\"><LineStyle><color>" +
           KmlColor(t.color_rgb, "ff") + "</color><width>2</width></LineStyle></Style>\n";
  }
  const double limit = BankColorLimit(cells);
  if (!cells.empty()) {
    for (int b = 0; b < kBankBins; ++b) {
      out += Format("<Style id=\"bank_%02d\"><LineStyle><width>0</width></LineStyle><PolyStyle>"
                    "<color>%s</color><outline>0</outline></PolyStyle></Style>\n",
                    b, KmlColor(BankColorRgb(BinBank(b, limit), limit), "cc").c_str());
    }
  }
  out += "<Folder>\n<name>trajectories</name>\n";
  for (const GeoTrack& t : tracks) {
    out += "<Placemark>\n<name>" + XmlEscape(t.name) + "</name>\n" +
           Format("<description>%zu poses</description>\n", t.trajectory->size()) +
           "<styleUrl>#" + StyleId(t.name) +
           "</styleUrl>\n<LineString>\n<tessellate>1</tessellate>\n"
           "<altitudeMode>clampToGround</altitudeMode>\n<coordinates>\n";
    for (const Pose2& p : t.trajectory->poses) {
      AppendLonLat(&out, plane.FromLocal(p.north, p.east), false);
      out += '\n';
    }
    out += "</coordinates>\n</LineString>\n</Placemark>\n";
  }
  out += "</Folder>\n";
  if (!cells.empty()) {
    out += Format("<Folder>\n<name>terrain map (bank angle, -%.2f to %.2f deg)</name>\n",
                  RadToDeg(limit), RadToDeg(limit));
    for (const GeoCell& c : cells) {
      out += Format("<Placemark><name>%.2f deg</name><styleUrl>#bank_%02d</styleUrl><Polygon>"
                    "<altitudeMode>clampToGround</altitudeMode><outerBoundaryIs><LinearRing>"
                    "<coordinates>",
                    RadToDeg(c.bank_rad), BankBin(c.bank_rad, limit));
      bool first = true;
      for (const Geodetic& g : CellRing(plane, c)) {
        if (!first) out += ' ';
        first = false;
        AppendLonLat(&out, g, false);
      }
      out += "</coordinates></LinearRing></outerBoundaryIs></Polygon></Placemark>\n";
    }
    out += "</Folder>\n";
  }
  out += "</Document>\n</kml>\n";
  return out;
}

std::string GeoJsonTracks(const GeoOrigin& origin, const std::vector<GeoTrack>& tracks) {
  const LocalTangentPlane plane(origin);
  std::string out = "{\"type\":\"FeatureCollection\",\"features\":[\n";
  for (size_t k = 0; k < tracks.size(); ++k) {
    const Trajectory& t = *tracks[k].trajectory;
    out += "{\"type\":\"Feature\",\"properties\":{\"name\":\"" + JsonEscape(tracks[k].name) +
           "\",\"poses\":" + std::to_string(t.size()) + ",\"stroke\":\"#" + tracks[k].color_rgb +
           "\"";
    if (t.size() > 0) {
      out += ",\"start_time\":";
      AppendFixed(&out, t.times.front(), 6);
      out += ",\"end_time\":";
      AppendFixed(&out, t.times.back(), 6);
    }
    out += "},\"geometry\":{\"type\":\"LineString\",\"coordinates\":[";
    for (size_t i = 0; i < t.size(); ++i) {
      if (i > 0) out += ',';
      AppendLonLat(&out, plane.FromLocal(t.poses[i].north, t.poses[i].east), true);
    }
    out += "]}}";
    out += k + 1 < tracks.size() ? ",\n" : "\n";
  }
  out += "]}\n";
  return out;
}

std::string GeoJsonCells(const GeoOrigin& origin, const std::vector<GeoCell>& cells) {
  const LocalTangentPlane plane(origin);
  const double limit = BankColorLimit(cells);
  std::string out = "{\"type\":\"FeatureCollection\",\"features\":[\n";
  for (size_t k = 0; k < cells.size(); ++k) {
    const GeoCell& c = cells[k];
    out += "{\"type\":\"Feature\",\"properties\":{\"bank_rad\":";
    AppendFixed(&out, c.bank_rad, 9);
    out += ",\"bank_deg\":";
    AppendFixed(&out, RadToDeg(c.bank_rad), 4);
    out += ",\"visits\":" + std::to_string(c.visits) + ",\"fill\":\"#" +
           BankColorRgb(c.bank_rad, limit) +
           "\",\"fill-opacity\":0.8,\"stroke-width\":0},\"geometry\":{\"type\":\"Polygon\","
           "\"coordinates\":[[";
    bool first = true;
    for (const Geodetic& g : CellRing(plane, c)) {
      if (!first) out += ',';
      first = false;
      AppendLonLat(&out, g, true);
    }
    out += "]]}}";
    out += k + 1 < cells.size() ? ",\n" : "\n";
  }
  out += "]}\n";
  return out;
}

}  // namespace wheelslam::common
