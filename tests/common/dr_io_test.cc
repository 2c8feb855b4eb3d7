// DR reader: both formats, and every kind of bad input named by file and row.
#include "common/dr_io.h"

#include <filesystem>
#include <fstream>
#include <limits>

#include <gtest/gtest.h>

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
  const DrSequence b = ReadDrFile(WriteFile("b.txt", "0 0 0.48 -0.01\n0.1\t0.5 0.001 -0.011\n"));
  ASSERT_EQ(b.rows.size(), 2u);
  EXPECT_DOUBLE_EQ(b.rows[1].roll, -0.011);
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
  ExpectDataError(WriteFile("cols.csv", "0,0,0.4\n0.1,0.5,0.0\n"), "expected 4 columns");
  ExpectDataError(WriteFile("word.csv", "0,0,0.4,0\n0.1,0.5,abc,0\n"), "'abc' is not a number");
  ExpectDataError(WriteFile("one.bin", EncodeDrBinary({rows[0]})), "at least 2");
}

}  // namespace
}  // namespace wheelslam::common
