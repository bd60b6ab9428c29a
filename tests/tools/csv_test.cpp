// Waypoint CSV: accepted forms and every malformed row named by number.
#include <gtest/gtest.h>

#include "ddmr/host/io.hpp"

using namespace ddmr;

TEST(WaypointCsv, HeaderCommentsAndBlankLinesAreAccepted) {
    const auto pts = host::parse_waypoints_csv("# path\nx,y\n0,0\n\n 1.5 , -2 \n3,4\n", "p.csv");
    ASSERT_EQ(pts.size(), 3u);
    EXPECT_DOUBLE_EQ(pts[1].x(), 1.5);
    EXPECT_DOUBLE_EQ(pts[1].y(), -2.0);
}

namespace {
std::string error_of(const std::string& text) {
    try {
        host::parse_waypoints_csv(text, "p.csv");
    } catch (const host::InputError& e) {
        return e.what();
    }
    return "";
}
}  // namespace

TEST(WaypointCsv, MalformedRowsAreNamed) {
    EXPECT_EQ(error_of("0,0\n1,1\n2;2\n"), "p.csv: row 3: expected 2 columns \"x,y\", got \"2;2\"");
    EXPECT_EQ(error_of("0,0\n1,one\n"), "p.csv: row 2: not two numbers: \"1,one\"");
    EXPECT_EQ(error_of("0,0\n1,1,1\n"), "p.csv: row 2: expected 2 columns \"x,y\", got \"1,1,1\"");
    EXPECT_EQ(error_of("0,0\n1,\n"), "p.csv: row 2: not two numbers: \"1,\"");
    EXPECT_EQ(error_of("0,0\n0,0\n"), "p.csv: row 2: repeats the previous waypoint");
    EXPECT_EQ(error_of("x,y\n0,0\n"), "p.csv: needs at least 2 waypoints, found 1");
    EXPECT_EQ(error_of("0,0\ninf,1\n"), "p.csv: row 2: non-finite coordinate: \"inf,1\"");
}

TEST(WaypointCsv, MoreThanTheFirmwaresCapacityIsNamed) {
    std::string text;
    for (std::size_t k = 0; k < ddmr::fw::kMaxWaypoints; ++k) text += std::to_string(k) + ",0\n";
    EXPECT_EQ(host::parse_waypoints_csv(text, "p.csv").size(), ddmr::fw::kMaxWaypoints);
    text += "-1,0\n";
    EXPECT_EQ(error_of(text), "p.csv: row " + std::to_string(ddmr::fw::kMaxWaypoints + 1) + ": more than " +
                                  std::to_string(ddmr::fw::kMaxWaypoints) +
                                  " waypoints (the firmware's fixed capacity, fw::kMaxWaypoints)");
}

TEST(TelemetryCsv, HeaderHasUnitsAndRowsHaveTheSameColumnCount) {
    const std::string h = host::telemetry_csv_header();
    EXPECT_EQ(h.rfind("cycle,state,fault,flags,t[s],x_ref[m]", 0), 0u);
    ddmr::fw::Record r;
    r.cycle = 12;
    r.t = 0.012;
    char buf[4096];
    const std::size_t n = host::format_telemetry_row(r, buf, sizeof buf);
    const std::string row(buf, n);
    EXPECT_EQ(row.rfind("12,0,0,0,0.012,", 0), 0u);
    EXPECT_EQ(std::count(row.begin(), row.end(), ','), std::count(h.begin(), h.end(), ','));
}
