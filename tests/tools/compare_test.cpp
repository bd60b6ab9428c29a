// The paper's claims, from the metrics of `ddmr compare`'s cases (paper circle, 40 s).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>

#include <sys/wait.h>

#include <gtest/gtest.h>

#include "ddmr/study/compare.hpp"

using namespace ddmr;
namespace fs = std::filesystem;

namespace {
const std::vector<study::CaseResult>& study_cases() {
    static const std::vector<study::CaseResult> r = [] {
        host::AppConfig base = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
        std::vector<study::CaseSpec> cases;
        for (study::CaseSpec& c : study::make_cases(base)) {
            if (c.scenario != "circle" && c.scenario != "payload") continue;
            if (c.estimator != host::kInnerEstimatorNames[0].value) continue;  // the claims: the default estimator
            c.config.telemetry = false;
            cases.push_back(c);
        }
        return study::run_cases(cases, 2, "compare-test");
    }();
    return r;
}
const fw::RunMetrics& metrics(const std::string& scenario, fw::KinematicLaw k, fw::DynamicLaw d) {
    for (const study::CaseResult& r : study_cases())
        if (r.spec.scenario == scenario && r.spec.kinematic == k && r.spec.dynamic == d) {
            EXPECT_TRUE(r.error.empty()) << r.error;
            return r.run.metrics;
        }
    ADD_FAILURE() << "case missing";
    static fw::RunMetrics none;
    return none;
}
using K = fw::KinematicLaw;
using D = fw::DynamicLaw;
}  // namespace

TEST(PaperClaim, TwoTsmTorqueVariationIsBelowAHundredthOfLsm) {
    for (K k : {K::pursuit, K::kanayama}) {
        const double tv2 = metrics("circle", k, D::twotsm).tv_per_s(), tvl = metrics("circle", k, D::lsm).tv_per_s();
        EXPECT_LT(tv2, tvl / 100.0) << host::to_string(k) << ": 2TSM " << tv2 << " Nm/s, LSM " << tvl;
        EXPECT_GT(tvl, 1e4);  // LSM chatters: the comparison is not against a quiet baseline
    }
}

TEST(PaperClaim, TwoTsmOmegaErrorIsNoLargerThanLsmAndTsm) {
    for (K k : {K::pursuit, K::kanayama}) {
        const double w2 = metrics("circle", k, D::twotsm).best_rms_ew();
        EXPECT_LE(w2, metrics("circle", k, D::lsm).best_rms_ew()) << host::to_string(k);
        EXPECT_LE(w2, metrics("circle", k, D::tsm).best_rms_ew()) << host::to_string(k);
    }
}

TEST(PaperClaim, KanayamaWithTwoTsmTracksWithinFiveMillimetres) {
    EXPECT_LE(metrics("circle", K::kanayama, D::twotsm).best_rms_distance(), 0.005);
}

TEST(PaperClaim, PayloadKeepsTwoTsmWithinTwiceNominal) {
    const double nominal = metrics("circle", K::kanayama, D::twotsm).best_rms_distance();
    const double loaded = metrics("payload", K::kanayama, D::twotsm).best_rms_distance();
    EXPECT_LE(loaded, 2.0 * nominal);
    // The payload really changed the plant: the velocity errors moved.
    EXPECT_NE(metrics("payload", K::kanayama, D::twotsm).max_ew, metrics("circle", K::kanayama, D::twotsm).max_ew);
}

TEST(PaperClaim, TsmSingularityGuardIsCountedAndPursuitTrailsByVrOverKv) {
    EXPECT_GT(metrics("circle", K::kanayama, D::tsm).guard_hits, 0u);
    EXPECT_EQ(metrics("circle", K::kanayama, D::twotsm).guard_hits, 0u);
    for (D d : {D::lsm, D::tsm, D::twotsm})
        EXPECT_NEAR(metrics("circle", K::pursuit, d).best_rms_distance(), 0.5, 0.05);
}

TEST(CompareTables, OneRowPerCaseWithEveryMetric) {
    const std::string csv = study::metrics_csv(study_cases());
    EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), static_cast<long>(study_cases().size()) + 1);
    EXPECT_NE(csv.find("rms_distance_m,max_distance_m,rms_ev_m_s"), std::string::npos);
    EXPECT_NE(csv.find("circle-kanayama-2tsm,circle,kanayama,2tsm,backward_difference,run,"), std::string::npos);
    const std::string md = study::metrics_markdown(study_cases());
    EXPECT_NE(md.find("### Scenario: circle"), std::string::npos);
    EXPECT_NE(md.find("| kanayama | 2TSM | backward_difference |"), std::string::npos);
}

// The study of issue 14: every extra scenario with Kanayama's law, every law and every estimator.
TEST(CompareCases, TheExtraScenariosForEveryLawAndEstimator) {
    const host::AppConfig base = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    const auto cases = study::make_cases(base);
    const std::size_t n_est = std::size(host::kInnerEstimatorNames);
    EXPECT_EQ(cases.size(), n_est * (4 * 2 * 4 + std::size(study::kExtraScenarios) * 4));
    const auto get = [&](const std::string& name) -> const study::CaseSpec& {
        for (const auto& c : cases)
            if (c.name == name) return c;
        ADD_FAILURE() << name << " missing";
        return cases.front();
    };
    EXPECT_EQ(get("quant4096-kanayama-2tsm").config.sensors.counts_per_rev, 4096);
    EXPECT_EQ(get("quant4096-kanayama-2tsm").config.sensors.feedback_delay_s, 0.0);
    EXPECT_EQ(get("delay2ms-kanayama-lsm").config.sensors.counts_per_rev, 0);
    EXPECT_EQ(get("delay2ms-kanayama-lsm").config.sensors.feedback_delay_s, 0.002);
    EXPECT_EQ(get("enc16384-kanayama-pi").config.sensors.counts_per_rev, 16384);
    EXPECT_EQ(get("enc1024-kanayama-tsm").config.sensors.feedback_delay_s, 0.002);
    EXPECT_EQ(get("torque20-kanayama-2tsm").config.cycle.torque_limit_nm, 20.0);
    const auto& off = get("offpath2m-kanayama-2tsm").config;
    EXPECT_NEAR(std::hypot(off.cycle.initial_pose.x_m - 5.0, off.cycle.initial_pose.y_m), 2.0, 1e-12);
    EXPECT_EQ(off.plant.initial_pose.x_m, off.cycle.initial_pose.x_m);  // the robot really starts there
    EXPECT_EQ(get("eight_fast-kanayama-pi").config.trajectory.eight_period_s, base.trajectory.eight_period_s / 2.0);
    for (const auto& c : cases) EXPECT_EQ(c.config.cycle.inner_estimator, c.estimator) << c.name;
}

namespace {
bool debian_matplotlib() { return std::system("/usr/bin/python3 -c 'import matplotlib' >/dev/null 2>&1") == 0; }
}  // namespace

TEST(FigureScript, ProducesNonEmptyPngsFromASmallGeneratedStudy) {
    if (!debian_matplotlib())
        GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3 (tools/setup installs python3-matplotlib): "
                        "the figure script was NOT tested";
    const fs::path d = fs::temp_directory_path() / "ddmr_plot_test";
    fs::remove_all(d);
    // A small study written by the real code: 2 s cases on the circle.
    host::AppConfig base = host::load_app_config(DDMR_SOURCE_DIR "/config/paper.yaml");
    base.duration_s = 2.0;
    std::vector<study::CaseSpec> cases;
    for (study::CaseSpec& c : study::make_cases(base)) {
        // the figures' cases: the paper's scenarios with the default estimator (as run_compare gives them telemetry)
        if (!study::is_paper_scenario(c.scenario) || c.estimator != host::kInnerEstimatorNames[0].value) continue;
        c.config.out_dir = (d / "cases" / c.name).string();
        c.config.cycle.telemetry_every = 10;
        cases.push_back(c);
    }
    const auto rs = study::run_cases(cases, 2, "plot-test");
    std::ofstream(d / "metrics.csv") << study::metrics_csv(rs);
    const std::string cmd = "/usr/bin/python3 " DDMR_SOURCE_DIR "/study/plot_compare.py " + d.string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0);
    int pngs = 0;
    for (const auto& e : fs::directory_iterator(d / "figures")) {
        EXPECT_GT(fs::file_size(e.path()), 1000u) << e.path();
        ++pngs;
    }
    EXPECT_EQ(pngs, 14);  // Figs. 5–9 × 2 laws + 4 overviews
}

TEST(FigureScript, BadInputIsNamedWithExitCodeTwo) {
    if (!debian_matplotlib())
        GTEST_SKIP() << "matplotlib is not installed for /usr/bin/python3: the figure script was NOT tested";
    const fs::path d = fs::temp_directory_path() / "ddmr_plot_bad";
    fs::remove_all(d);
    fs::create_directories(d);
    const std::string cmd =
        "/usr/bin/python3 " DDMR_SOURCE_DIR "/study/plot_compare.py " + d.string() + " >/dev/null 2>&1";
    const int rc = std::system(cmd.c_str());
    EXPECT_TRUE(WIFEXITED(rc) && WEXITSTATUS(rc) == 2);
}
