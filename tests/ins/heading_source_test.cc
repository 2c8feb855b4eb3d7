// alignment.initial_heading_deg: auto: the heading of a position track's first straight (north /
// east or latitude / longitude; straightness and length checked, one DataError naming file and
// line otherwise), the circular mean of an IMU CSV's heading column over the static start, and
// the config's rule that auto needs one of the two.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "apps/ins_options.h"
#include "common/angles.h"
#include "common/config.h"
#include "common/error.h"
#include "common/trajectory_io.h"
#include "ins/heading_source.h"
#include "ins/imu_reader.h"
#include "ins/wheel_ins.h"

namespace wheelslam::ins {
namespace {

namespace fs = std::filesystem;
using common::DegToRad;
using common::RadToDeg;

class HeadingSourceTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("wheelslam_heading_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string Write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p, std::ios::binary) << text;
    return p.string();
  }
  // A track standing still for `still` rows (centimetre jitter), then straight at `heading_deg`
  // for `straight_m`, then turning 90 deg to the left.
  static std::string NorthEastTrack(double heading_deg, double straight_m, int still = 20) {
    std::string t = "time,north,east\n";
    const double h = DegToRad(heading_deg);
    double n = 5.0, e = -3.0, time = 0.0;
    for (int i = 0; i < still; ++i, time += 0.1) {
      t += common::Format("%.1f,%.4f,%.4f\n", time, n + 0.01 * ((i % 3) - 1), e);
    }
    for (double s = 0.5; s <= straight_m; s += 0.5, time += 0.1) {
      t += common::Format("%.1f,%.4f,%.4f\n", time, n + s * std::cos(h), e + s * std::sin(h));
    }
    n += straight_m * std::cos(h);
    e += straight_m * std::sin(h);
    for (double s = 0.5; s <= 30.0; s += 0.5, time += 0.1) {
      t += common::Format("%.1f,%.4f,%.4f\n", time, n + s * std::cos(h - 1.5707963),
                          e + s * std::sin(h - 1.5707963));
    }
    return t;
  }
  void ExpectDataError(const HeadingTrackOptions& o, const std::vector<std::string>& fragments) {
    try {
      HeadingFromTrack(o);
      FAIL() << "no error";
    } catch (const common::DataError& e) {
      for (const std::string& f : fragments) EXPECT_NE(std::string(e.what()).find(f), std::string::npos) << e.what();
    }
  }
  fs::path dir_;
};

TEST_F(HeadingSourceTest, FirstStraightOfANorthEastTrack) {
  for (double heading : {30.0, -150.0, 179.0}) {
    HeadingTrackOptions o;
    o.file = Write("ne.csv", NorthEastTrack(heading, 40.0));
    const TrackHeading h = HeadingFromTrack(o);
    EXPECT_NEAR(RadToDeg(common::WrapAngle(h.heading_rad - DegToRad(heading))), 0.0, 0.05);
    EXPECT_GE(h.length_m, 20.0);
    EXPECT_LT(h.length_m, 20.6);
    EXPECT_LT(h.max_deviation_m, 0.02);
  }
}

TEST_F(HeadingSourceTest, FirstStraightOfALatitudeLongitudeTrack) {
  // WID's GNSS.csv layout: Timestamp, Lat_GNSS, Long_GNSS, ...; a straight at bearing 120 deg
  // near Haifa (the bearing from the great-circle formula, independent of the reader's local
  // projection).
  const double lat0 = 32.7655346, lon0 = 35.0136362, bearing = DegToRad(120.0);
  const double R = 6378137.0;
  std::string t = "Timestamp,Lat_GNSS,Long_GNSS,Height_GNSS\n";
  for (int i = 0; i < 60; ++i) {
    const double s = i < 10 ? 0.0 : 0.5 * (i - 9);
    const double lat = lat0 + RadToDeg(s * std::cos(bearing) / R);
    const double lon = lon0 + RadToDeg(s * std::sin(bearing) / (R * std::cos(DegToRad(lat0))));
    t += common::Format("%d.0,%.9f,%.9f,457.8\n", i, lat, lon);
  }
  HeadingTrackOptions o;
  o.file = Write("gnss.csv", t);
  o.latitude_column = "Lat_GNSS";
  o.longitude_column = "Long_GNSS";
  const TrackHeading h = HeadingFromTrack(o);
  EXPECT_NEAR(RadToDeg(h.heading_rad), 120.0, 0.01);
}

TEST_F(HeadingSourceTest, BadTracksGiveOneClearError) {
  HeadingTrackOptions o;
  o.file = Write("short.csv", NorthEastTrack(10.0, 8.0));  // turns after 8 m
  ExpectDataError(o, {"short.csv", "line", "not straight", "max_deviation_m"});
  o.distance_m = 100.0;
  o.file = Write("never.csv", NorthEastTrack(10.0, 40.0));
  o.max_deviation_m = 1000.0;
  ExpectDataError(o, {"never.csv", "never gets 100.0 m"});
  o = HeadingTrackOptions();
  o.file = Write("nan.csv", "north,east\n0,0\n1,nan\n");
  ExpectDataError(o, {"nan.csv", "line 3", "not a finite number"});
  o.file = Write("cols.csv", "north,east\n0,0\n1\n");
  ExpectDataError(o, {"cols.csv", "line 3", "1 columns"});
  o.file = Write("names.csv", "n,e\n0,0\n");
  ExpectDataError(o, {"names.csv", "no column 'north'"});
  o.file = (dir_ / "absent.csv").string();
  ExpectDataError(o, {"absent.csv", "cannot open"});
}

// A static IMU whose axle (+z) is level (the sensor's x axis down), and a heading per sample.
ImuData StaticData(const std::vector<double>& heading_deg) {
  ImuData d;
  d.source = "static.csv";
  for (size_t i = 0; i < 1000; ++i) {
    ImuSample s;
    s.time = 0.01 * static_cast<double>(i);
    s.gyro.setZero();
    s.accel = Eigen::Vector3d(-9.80665, 0.0, 0.0);
    d.samples.push_back(s);
    d.rows.push_back(static_cast<long>(i) + 2);
    d.heading.push_back(DegToRad(heading_deg[i % heading_deg.size()]));
  }
  return d;
}

TEST_F(HeadingSourceTest, AutoTakesTheCircularMeanOfTheHeadingColumn) {
  InsOptions o;
  o.alignment.static_duration_s = 5.0;
  o.alignment.initial_heading_auto = true;
  o.file.heading_column = "heading";
  o.alignment.initial_heading_rad = DegToRad(77.0);  // unused with auto
  const Alignment al = AlignStatic(StaticData({359.0, 1.0, 0.5, 359.5}), o);
  EXPECT_EQ(al.heading_source, "imu_file.heading_column");
  // Around north: the arithmetic mean would be 180 deg.
  EXPECT_NEAR(RadToDeg(common::WrapAngle(al.initial_heading)), 0.0, 1e-9);
  EXPECT_NEAR(RadToDeg(ComputeVehicleAxes(al.C_bn, o.mounting.axle_axis).heading), 0.0, 1e-9);
  const Alignment al2 = AlignStatic(StaticData({44.0, 46.0}), o);
  EXPECT_NEAR(RadToDeg(ComputeVehicleAxes(al2.C_bn, o.mounting.axle_axis).heading), 45.0, 1e-9);
}

TEST_F(HeadingSourceTest, AutoTakesTheTrackWhenTheFileHasNoHeadingColumn) {
  InsOptions o;
  o.alignment.static_duration_s = 5.0;
  o.alignment.initial_heading_auto = true;
  o.alignment.heading_track.file = Write("ne.csv", NorthEastTrack(-63.0, 40.0));
  ImuData d = StaticData({0.0});
  d.heading.clear();
  const Alignment al = AlignStatic(d, o);
  EXPECT_EQ(al.heading_source, "heading_track " + o.alignment.heading_track.file);
  EXPECT_NEAR(RadToDeg(ComputeVehicleAxes(al.C_bn, o.mounting.axle_axis).heading), -63.0, 0.05);
  // Without either source: one ConfigError naming the key.
  o.alignment.heading_track.file.clear();
  try {
    AlignStatic(d, o);
    FAIL() << "no error";
  } catch (const common::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("initial_heading_deg: auto"), std::string::npos);
  }
}

TEST_F(HeadingSourceTest, ConfigKeys) {
  common::Config c = common::Config::FromString(
      "ins:\n  alignment:\n    initial_heading_deg: auto\n    heading_track:\n"
      "      file: gnss.csv\n      latitude_column: Lat_GNSS\n      longitude_column: Long_GNSS\n"
      "      distance_m: 25\n",
      "auto.yaml");
  const InsOptions o = apps::ReadInsOptions(&c);
  c.CheckAllKeysUsed();
  EXPECT_TRUE(o.alignment.initial_heading_auto);
  EXPECT_EQ(o.alignment.heading_track.file, "gnss.csv");
  EXPECT_EQ(o.alignment.heading_track.distance_m, 25.0);
  common::Config n = common::Config::FromString(
      "ins:\n  alignment:\n    initial_heading_deg: 12.5\n", "fixed.yaml");
  EXPECT_FALSE(apps::ReadInsOptions(&n).alignment.initial_heading_auto);
  const auto expect_config_error = [](const std::string& yaml, const std::string& fragment) {
    common::Config b = common::Config::FromString(yaml, "bad.yaml");
    try {
      apps::ReadInsOptions(&b);
      FAIL() << "no error for " << yaml;
    } catch (const common::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_config_error("ins:\n  alignment:\n    initial_heading_deg: auto\n",
                      "needs a heading source");
  expect_config_error("ins:\n  alignment:\n    initial_heading_deg: north\n",
                      "ins.alignment.initial_heading_deg");
  expect_config_error(
      "ins:\n  alignment:\n    initial_heading_deg: auto\n    heading_track:\n      file: g.csv\n"
      "      latitude_column: Lat\n",
      "latitude_column and longitude_column go together");
  expect_config_error("ins:\n  imu_file:\n    heading_unit: grad\n", "heading_unit");
}

TEST_F(HeadingSourceTest, ReaderReadsTheHeadingColumn) {
  ImuFileOptions o;
  o.heading_column = "yaw";
  const std::string path = Write(
      "imu.csv",
      "time,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z,yaw\n0.00,0,0,0,-9.8,0,0,90\n"
      "0.01,0,0,0,-9.8,0,0,-90.5\n");
  const ImuData d = ReadImuFile(path, o);
  ASSERT_EQ(d.heading.size(), 2u);
  EXPECT_NEAR(d.heading[0], DegToRad(90.0), 1e-12);
  EXPECT_NEAR(d.heading[1], DegToRad(-90.5), 1e-12);
  try {
    ReadImuFile(Write("bad.csv", "time,gyro_x,gyro_y,gyro_z,accel_x,accel_y,accel_z,yaw\n"
                                 "0.00,0,0,0,-9.8,0,0,x\n"),
                o);
    FAIL() << "no error";
  } catch (const common::DataError& e) {
    EXPECT_NE(std::string(e.what()).find("line 2: column 'yaw'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace wheelslam::ins
