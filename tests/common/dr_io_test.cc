// DR reader: both formats, and every kind of bad input named by file and row.
#include "common/dr_io.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

#include "common/angles.h"
#include "common/error.h"

namespace wheelslam::common {
namespace {

namespace fs = std::filesystem;

class DrIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("wheelslam_dr_io_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string WriteFile(const std::string& name, const std::string& content) {
    const std::string path = (dir_ / name).string();
    std::ofstream(path, std::ios::binary) << content;
    return path;
  }
  std::vector<DrRow> GoodRows() const {
    return {{0.0, 0.0, 0.48, -0.01}, {0.1, 0.5, 0.001, -0.011}, {0.2, 0.5, -0.002, -0.012}};
  }
  void ExpectDataError(const std::string& path, const std::string& fragment) {
    try {
      ReadDrFile(path);
      FAIL() << "accepted " << path;
    } catch (const DataError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(path), std::string::npos) << what;
      EXPECT_NE(what.find(fragment), std::string::npos) << what;
    }
  }
  fs::path dir_;
};

TEST_F(DrIoTest, BinaryRoundTrip) {
  const auto rows = GoodRows();
  const DrSequence seq = ReadDrFile(WriteFile("dr.bin", EncodeDrBinary(rows)));
  ASSERT_EQ(seq.rows.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_EQ(seq.rows[i].time, rows[i].time);
    EXPECT_EQ(seq.rows[i].distance, rows[i].distance);
    EXPECT_EQ(seq.rows[i].heading_increment, rows[i].heading_increment);
    EXPECT_EQ(seq.rows[i].roll, rows[i].roll);
  }
}

TEST_F(DrIoTest, TextWithHeaderCommaAndWhitespace) {
  const DrSequence a =
      ReadDrFile(WriteFile("a.csv", "time,d,dphi,roll\n0,0,0.48,-0.01\n0.1, 0.5, 0.001, -0.011\n"));
  ASSERT_EQ(a.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(a.rows[1].heading_increment, 0.001);
  const DrSequence b = ReadDrFile(
      WriteFile("b.txt", "time distance heading_increment roll\n0 0 0.48 -0.01\n0.1 0.5 0.001 -0.011\n"));
  ASSERT_EQ(b.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(b.rows[1].roll, -0.011);
}

// The text as the project writes it (%.17g: every double reads back to the same bits).
std::string TextRows(const std::vector<DrRow>& rows, const std::string& header,
                     const std::vector<int>& order, char separator, double angle_scale = 1.0) {
  std::string text = header.empty() ? "" : header + "\n";
  char buffer[64];
  for (const DrRow& r : rows) {
    const double v[4] = {r.time, r.distance, r.heading_increment * angle_scale, r.roll * angle_scale};
    for (size_t k = 0; k < order.size(); ++k) {
      if (k > 0) text += separator;
      if (order[k] < 0) {
        text += "x";  // a column to ignore
        continue;
      }
      std::snprintf(buffer, sizeof buffer, "%.17g", v[order[k]]);
      text += buffer;
    }
    text += '\n';
  }
  return text;
}

std::vector<DrRow> SquareRows() {
  std::vector<DrRow> rows{{10.0, 0.0, 0.2, -0.02}};
  for (int i = 1; i < 200; ++i) {
    rows.push_back({10.0 + 0.1 * i, 0.5, (i % 50) < 3 ? 0.5236 : 0.0, -0.02 + 0.005 * std::sin(i * 0.37)});
  }
  return rows;
}

void ExpectSameRows(const std::vector<DrRow>& a, const std::vector<DrRow>& b) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].time, b[i].time) << i;
    EXPECT_EQ(a[i].distance, b[i].distance) << i;
    EXPECT_EQ(a[i].heading_increment, b[i].heading_increment) << i;
    EXPECT_EQ(a[i].roll, b[i].roll) << i;
  }
}

TEST_F(DrIoTest, TextColumnsAreFoundByHeaderNames) {
  const std::vector<DrRow> rows = SquareRows();
  // Swapped columns, an extra column, comma separated: the same rows, bit for bit.
  ExpectSameRows(ReadDrFile(WriteFile("swapped.csv",
                                      TextRows(rows, "roll,speed,distance,time,dphi", {3, -1, 1, 0, 2}, ','))).rows,
                 rows);
  // Aliases with units in brackets, tab separated, named .tsv.
  ExpectSameRows(ReadDrFile(WriteFile("units.tsv", TextRows(rows, "Time [s]\tDistance [m]\tRoll [rad]\tdHeading [rad]",
                                                            {0, 1, 3, 2}, '\t'))).rows,
                 rows);
  // Semicolons, and angles in degrees (converted once, at load).
  const std::vector<DrRow> deg =
      ReadDrFile(WriteFile("deg.txt", TextRows(rows, "t;ds;heading_increment_deg;roll_deg", {0, 1, 2, 3}, ';',
                                               180.0 / kPi))).rows;
  ASSERT_EQ(deg.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_NEAR(deg[i].heading_increment, rows[i].heading_increment, 1e-15) << i;
    EXPECT_NEAR(deg[i].roll, rows[i].roll, 1e-15) << i;
  }
  // Tab-separated names with spaces; data lines with tabs and spaces mixed.
  const std::vector<DrRow> mixed = ReadDrFile(WriteFile(
      "mixed.tsv", "# a comment\ntime [s]\td [m]\tdphi [rad]\troll\n10.0 0.0\t0.2 -0.02\n10.1\t0.5 0.0  -0.02\n")).rows;
  ASSERT_EQ(mixed.size(), 2u);
  EXPECT_EQ(mixed[1].time, 10.1);
  EXPECT_EQ(mixed[1].distance, 0.5);
  // Time in ms.
  const std::vector<DrRow> ms = ReadDrFile(WriteFile("ms.csv", "time_ms,d,dphi,roll\n10000,0,0.2,0\n10100,0.5,0,0\n")).rows;
  EXPECT_DOUBLE_EQ(ms[1].time, 10.1);
}

TEST_F(DrIoTest, TextWithoutHeaderNeedsAColumnList) {
  const std::vector<DrRow> rows = SquareRows();
  const std::string path = WriteFile("bare.txt", TextRows(rows, "", {2, 0, 1, 3}, ' '));
  ExpectDataError(path, "line 1 (row 0): no header line");
  DrReadOptions options;
  options.columns = ParseDrColumnList("dphi,time,distance,roll", "key input.columns");
  ExpectSameRows(ReadDrFile(path, options).rows, rows);
  // A column list wins over a header line, which is skipped.
  EXPECT_EQ(ParseDrColumnList("time distance - dphi roll", "--columns").size(), 5u);
  EXPECT_THROW(ParseDrColumnList("time,distance,roll", "key input.columns"), ConfigError);
  EXPECT_THROW(ParseDrColumnList("time,distance,dphi,roll,speed", "key input.columns"), ConfigError);
  EXPECT_THROW(ParseDrColumnList("time,distance,dphi,dheading", "key input.columns"), ConfigError);
  options.columns = ParseDrColumnList("time,distance,dphi,roll", "key input.columns");
  ExpectSameRows(ReadDrFile(WriteFile("both.csv", TextRows(rows, "a,b,c,d", {0, 1, 2, 3}, ',')), options).rows,
                 rows);
}

TEST_F(DrIoTest, TextHeaderErrorsNameTheFileAndLine) {
  ExpectDataError(WriteFile("dup.csv", "time,d,dphi,roll,bank\n0,0,0,0,0\n"),
                  "line 1 (header): columns 'roll' and 'bank' are both roll");
  ExpectDataError(WriteFile("none.csv", "time,d,speed,roll\n0,0,0,0\n"), "no heading_increment column");
  ExpectDataError(WriteFile("unit.csv", "time,distance [km],dphi,roll\n0,0,0,0\n"),
                  "unit 'km' is not one of m");
  ExpectDataError(WriteFile("count.csv", "time,d,dphi,roll\n0,0,0,0\n0.1,0.5,0\n"),
                  "line 3 (row 1): expected 4 columns (time, d, dphi, roll), got 3");
}

TEST_F(DrIoTest, FormatIsDetectedFromTheContent) {
  const std::vector<DrRow> rows = SquareRows();
  // Binary named .csv, text named .bin or without an extension.
  ExpectSameRows(ReadDrFile(WriteFile("binary.csv", EncodeDrBinary(rows))).rows, rows);
  ExpectSameRows(ReadDrFile(WriteFile("text.bin", TextRows(rows, "time,d,dphi,roll", {0, 1, 2, 3}, ','))).rows,
                 rows);
  ExpectSameRows(ReadDrFile(WriteFile("noext", TextRows(rows, "time d dphi roll", {0, 1, 2, 3}, ' '))).rows, rows);
  EXPECT_TRUE(IsTextDrFile(WriteFile("t.dat", "time,d,dphi,roll\n")));
  EXPECT_FALSE(IsTextDrFile(WriteFile("b.dat", EncodeDrBinary(rows))));
}

TEST_F(DrIoTest, RowsMustBeHalfAMetreApart) {
  std::vector<DrRow> metre = SquareRows();
  for (size_t i = 1; i < metre.size(); ++i) metre[i].distance = 1.0;
  ExpectDataError(WriteFile("metre.bin", EncodeDrBinary(metre)),
                  "row 1: distance increment 1 m; DR rows must be one every 0.5 m of travel");
  ExpectDataError(WriteFile("metre.csv", TextRows(metre, "time,d,dphi,roll", {0, 1, 2, 3}, ',')),
                  "metre.csv: row 1: distance increment 1 m");
  std::vector<DrRow> stop = SquareRows();
  stop[57].distance = 0.0;
  ExpectDataError(WriteFile("stop.bin", EncodeDrBinary(stop)), "row 57: distance increment 0 m");
  std::vector<DrRow> close = SquareRows();
  close[9].distance = 0.52;  // within the tolerance
  EXPECT_NO_THROW(ReadDrFile(WriteFile("close.bin", EncodeDrBinary(close))));
}

TEST_F(DrIoTest, ResamplingOnRequestHalvesMetreRows) {
  // 1 m rows with a constant turn of 0.02 rad per metre: 0.5 m rows with 0.01 rad each, times and
  // rolls halfway between.
  std::vector<DrRow> metre{{0.0, 0.0, 0.3, 0.01}};
  for (int i = 1; i <= 40; ++i) metre.push_back({0.5 * i, 1.0, 0.02, 0.01 + 0.001 * i});
  DrReadOptions options;
  options.spacing = DrSpacing::kResample;
  const std::vector<DrRow> half = ReadDrFile(WriteFile("metre.bin", EncodeDrBinary(metre)), options).rows;
  ASSERT_EQ(half.size(), 81u);
  EXPECT_EQ(half[0].heading_increment, 0.3);
  double heading = 0.0;
  for (size_t k = 1; k < half.size(); ++k) {
    EXPECT_EQ(half[k].distance, 0.5);
    EXPECT_NEAR(half[k].heading_increment, 0.01, 1e-15) << k;
    EXPECT_NEAR(half[k].time, 0.25 * k, 1e-12) << k;
    EXPECT_NEAR(half[k].roll, 0.01 + 0.0005 * k, 1e-15) << k;
    heading += half[k].heading_increment;
  }
  EXPECT_NEAR(heading, 0.8, 1e-12);  // the whole turn kept
  // Rows already 0.5 m apart come out the same (bit for bit through the reader, which resamples
  // only files that need it); a stop (zero rows) is passed over.
  std::vector<DrRow> rows = SquareRows();
  ExpectSameRows(ReadDrFile(WriteFile("half.bin", EncodeDrBinary(rows)), options).rows, rows);
  const std::vector<DrRow> again = ResampleDrRows(rows, 0.5);
  ASSERT_EQ(again.size(), rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    EXPECT_NEAR(again[i].heading_increment, rows[i].heading_increment, 1e-12) << i;
    EXPECT_NEAR(again[i].time, rows[i].time, 1e-12) << i;
    EXPECT_NEAR(again[i].roll, rows[i].roll, 1e-15) << i;
  }
  rows.insert(rows.begin() + 20, DrRow{rows[19].time + 0.05, 0.0, 0.0, rows[19].roll});
  EXPECT_EQ(ResampleDrRows(rows, 0.5).size(), rows.size() - 1);
}

TEST_F(DrIoTest, Seq1IsReadExactlyAsTheRawBytes) {
  const fs::path file = fs::path(WHEELSLAM_SHARED_DATA) / "wheelslam-seq1" / "wheel-ins_DR.bin";
  if (!fs::exists(file)) GTEST_SKIP() << "shared data absent: " << file;
  const DrSequence seq = ReadDrFile(file.string());
  std::ifstream in(file, std::ios::binary);
  std::vector<double> raw(seq.rows.size() * 4);
  in.read(reinterpret_cast<char*>(raw.data()), static_cast<std::streamsize>(raw.size() * 8));
  ASSERT_EQ(static_cast<size_t>(in.gcount()), raw.size() * 8);
  ASSERT_EQ(fs::file_size(file), raw.size() * 8);
  ASSERT_EQ(seq.rows.size(), 11697u);
  for (size_t i = 0; i < seq.rows.size(); ++i) {
    ASSERT_EQ(seq.rows[i].time, raw[4 * i]);
    ASSERT_EQ(seq.rows[i].distance, raw[4 * i + 1]);
    ASSERT_EQ(seq.rows[i].heading_increment, raw[4 * i + 2]);
    ASSERT_EQ(seq.rows[i].roll, raw[4 * i + 3]);
  }
  // Its text form with the columns swapped reads back to the same bits.
  ExpectSameRows(ReadDrFile(WriteFile("seq1.tsv", TextRows(seq.rows, "roll\tdphi\tdistance\ttime",
                                                           {3, 2, 1, 0}, '\t'))).rows,
                 seq.rows);
}

TEST_F(DrIoTest, BadInputNamesFileAndRow) {
  auto rows = GoodRows();
  ExpectDataError(WriteFile("trunc.bin", EncodeDrBinary(rows).substr(0, 70)), "truncated");
  ExpectDataError(WriteFile("empty.bin", ""), "empty");
  ExpectDataError((dir_ / "missing.bin").string(), "cannot open");
  auto nan = rows;
  nan[1].roll = std::numeric_limits<double>::quiet_NaN();
  ExpectDataError(WriteFile("nan.bin", EncodeDrBinary(nan)), "row 1");
  auto inf = rows;
  inf[2].distance = std::numeric_limits<double>::infinity();
  ExpectDataError(WriteFile("inf.bin", EncodeDrBinary(inf)), "row 2");
  auto back = rows;
  back[2].time = 0.05;
  ExpectDataError(WriteFile("back.bin", EncodeDrBinary(back)), "backwards");
  auto neg = rows;
  neg[1].distance = -0.5;
  ExpectDataError(WriteFile("neg.bin", EncodeDrBinary(neg)), "negative distance");
  auto turn = rows;
  turn[2].heading_increment = 7.0;
  ExpectDataError(WriteFile("turn.bin", EncodeDrBinary(turn)), "row 2: heading increment");
  ExpectDataError(WriteFile("cols.csv", "time,d,dphi,roll\n0,0,0.4\n0.1,0.5,0.0\n"), "expected 4 columns");
  ExpectDataError(WriteFile("word.csv", "time,d,dphi,roll\n0,0,0.4,0\n0.1,0.5,abc,0\n"),
                  "line 3 (row 1): column 3 (heading_increment): 'abc' is not a number");
  ExpectDataError(WriteFile("one.bin", EncodeDrBinary({rows[0]})), "at least 2");
}

}  // namespace
}  // namespace wheelslam::common
