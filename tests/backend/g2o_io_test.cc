// The g2o reader and writer: a good file, a round trip, and every kind of bad input giving one
// DataError that names file and line.
#include "backend/g2o_io.h"

#include <gtest/gtest.h>

#include <sstream>

#include "common/error.h"

namespace wheelslam::backend {
namespace {

const char kGood[] =
    "# a triangle\n"
    "VERTEX_SE2 0 0 0 0\n"
    "VERTEX_SE2 1 1 0 0\r\n"
    "VERTEX_SE2 2 1 1 1.5707963\n"
    "\n"
    "EDGE_SE2 0 1 1 0 0 100 0 0 100 0 400\n"
    "EDGE_SE2 1 2 0 1 1.5707963 100 0 0 100 0 400\n"
    "EDGE_SE2 2 0 -1 1 1.5707963 50 10 0 60 0 200\n";

G2oGraph Parse(const std::string& text) {
  std::istringstream in(text);
  return ReadG2o(in, "test.g2o");
}

/// The message of the DataError thrown for `text`, or "" if none.
std::string ErrorOf(const std::string& text) {
  try {
    Parse(text);
  } catch (const common::DataError& e) {
    return e.what();
  }
  return "";
}

TEST(G2oIoTest, ReadsVerticesEdgesAndLoops) {
  const G2oGraph g = Parse(kGood);
  ASSERT_EQ(g.ids.size(), 3u);
  ASSERT_EQ(g.edges.size(), 3u);
  EXPECT_EQ(g.num_loops(), 1);
  EXPECT_FALSE(g.edges[0].is_loop);
  EXPECT_TRUE(g.edges[2].is_loop);  // 2 -> 0: not consecutive
  EXPECT_EQ(g.edges[2].from, 2);
  EXPECT_EQ(g.edges[2].to, 0);
  EXPECT_DOUBLE_EQ(g.poses[2].heading, 1.5707963);
  // Upper triangle I11 I12 I13 I22 I23 I33 into a symmetric matrix.
  EXPECT_DOUBLE_EQ(g.edges[2].information(0, 1), 10.0);
  EXPECT_DOUBLE_EQ(g.edges[2].information(1, 0), 10.0);
  EXPECT_DOUBLE_EQ(g.edges[2].information(1, 1), 60.0);
  EXPECT_DOUBLE_EQ(g.edges[2].information(2, 2), 200.0);
}

TEST(G2oIoTest, RoundTrip) {
  const G2oGraph g = Parse(kGood);
  std::ostringstream out;
  WriteG2o(out, g, g.poses);
  const G2oGraph h = Parse(out.str());
  ASSERT_EQ(h.ids, g.ids);
  ASSERT_EQ(h.edges.size(), g.edges.size());
  for (size_t i = 0; i < g.poses.size(); ++i) {
    EXPECT_NEAR(h.poses[i].north, g.poses[i].north, 1e-8);
    EXPECT_NEAR(h.poses[i].heading, g.poses[i].heading, 1e-8);
  }
  for (size_t k = 0; k < g.edges.size(); ++k) {
    EXPECT_TRUE(h.edges[k].information.isApprox(g.edges[k].information, 1e-8));
    EXPECT_EQ(h.edges[k].is_loop, g.edges[k].is_loop);
  }
}

TEST(G2oIoTest, NonConsecutiveIdsAreLoopsEvenWhenSparse) {
  const G2oGraph g = Parse(
      "VERTEX_SE2 10 0 0 0\nVERTEX_SE2 11 1 0 0\nVERTEX_SE2 20 2 0 0\n"
      "EDGE_SE2 10 11 1 0 0 1 0 0 1 0 1\nEDGE_SE2 11 20 1 0 0 1 0 0 1 0 1\n");
  EXPECT_FALSE(g.edges[0].is_loop);
  EXPECT_TRUE(g.edges[1].is_loop);
  EXPECT_EQ(g.edges[1].to, 2);
}

TEST(G2oIoTest, BadInputNamesFileAndLine) {
  const std::string v = "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\n";
  struct Case {
    std::string text, expected;
  };
  const Case cases[] = {
      {v + "EDGE_SE2 0 1 1 0 0 1 0 0 1 0\n", "test.g2o:3: EDGE_SE2 needs 11 fields"},
      {"VERTEX_SE2 0 0 0\n", "test.g2o:1: VERTEX_SE2 needs 4 fields"},
      {v + "VERTEX_SE2 2 1 zero 0\n", "test.g2o:3: y: expected a number, got 'zero'"},
      {v + "VERTEX_SE2 2 1 nan 0\n", "test.g2o:3: y: not finite"},
      {v + "VERTEX_SE3:QUAT 2 0 0 0 0 0 0 1\n", "test.g2o:3: unknown tag 'VERTEX_SE3:QUAT'"},
      {v + "VERTEX_SE2 1 5 5 0\n", "test.g2o:3: duplicate vertex id 1"},
      {v + "VERTEX_SE2 -4 5 5 0\n", "test.g2o:3: vertex id: id out of range"},
      {v + "VERTEX_SE2 2.5 5 5 0\n", "test.g2o:3: vertex id: expected an integer id"},
      {v + "EDGE_SE2 0 7 1 0 0 1 0 0 1 0 1\n", "test.g2o:3: edge to unknown vertex id 7"},
      {v + "EDGE_SE2 1 1 1 0 0 1 0 0 1 0 1\n", "test.g2o:3: edge from a vertex to itself"},
      {v + "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 0\n", "test.g2o:3: information matrix is not positive"},
      {v + "EDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n", "test.g2o:3: information matrix is not positive"},
      {v + "EDGE_SE2 0 1 1 0 0 -1 0 0 1 0 1\n", "test.g2o:3: information matrix is not positive"},
      {v + "FIX 9\n", "test.g2o:3: FIX of unknown vertex id 9"},
      {"", "test.g2o: no VERTEX_SE2 in the file"},
      {"# only a comment\n", "test.g2o: no VERTEX_SE2 in the file"},
  };
  for (const Case& c : cases) {
    const std::string message = ErrorOf(c.text);
    EXPECT_EQ(message.rfind(c.expected, 0), 0u) << "got '" << message << "' for\n" << c.text;
  }
}

TEST(G2oIoTest, MissingFile) {
  EXPECT_THROW(ReadG2oFile("/nonexistent/graph.g2o"), common::DataError);
}

}  // namespace
}  // namespace wheelslam::backend
