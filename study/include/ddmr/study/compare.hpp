// ddmr/study/compare.hpp — `ddmr compare`: the paper's study (Section 5) and beyond, in simulation.
//
// Every combination of dynamic controller {LSM, TSM, 2TSM, PI} × kinematic law {pursuit,
// Kanayama} × scenario {paper circle, figure-eight, payload +50 % from mid-run (model unchanged),
// 4096-count encoders with 2 ms feedback delay}, and with Kanayama's law the extra scenarios
// (encoder ablation: quantisation only / delay only / both at 1024, 4096, 16384 counts;
// a 20 Nm torque limit; a start 2 m off the path; the eight twice as fast), each with every
// inner-loop estimator, is run in parallel on the machine's cores. The
// PI baseline is tuned first by a documented sweep (double pole p: K_p = 2p, K_i = p²; the p
// with the lowest RMS distance error on the quantised-encoder circle with Kanayama wins).
// Output in DIR: metrics.csv, metrics.md, pi_tuning.csv, results.md, cases/<case>/telemetry.csv
// (paper-circle cases at full rate; others decimated), and figures via study/plot_compare.py.
#pragma once

#include <string>
#include <vector>

#include "ddmr/host/app_config.hpp"
#include "ddmr/host/runner.hpp"

namespace ddmr::study {

struct CompareOptions {
    std::string config_file;  // base scenario (config/paper.yaml)
    std::string out_dir = "out/compare";
    double duration_s = 0.0;  // 0: the config's
    int jobs = 0;             // 0: hardware threads
    bool figures = true;
    std::string plot_script;  // path of plot_compare.py
};

struct CaseSpec {
    std::string name;      // e.g. "circle-kanayama-2tsm", "encoder-kanayama-2tsm-eso" (estimator other than the first)
    std::string scenario;  // kPaperScenarios or kExtraScenarios (compare.cpp)
    fw::InnerEstimator estimator = fw::InnerEstimator::backward_difference;
    fw::DynamicLaw dynamic;
    fw::KinematicLaw kinematic;
    host::AppConfig config;
};

struct CaseResult {
    CaseSpec spec;
    host::RunResult run;
    std::string error;  // non-empty if the case could not run
};

// The scenarios. The paper's four run with both kinematic laws; the extra ones (the
// encoder ablation, the torque limit, the large initial error, the fast eight) with Kanayama's.
// Every case runs once per inner-loop estimator (kInnerEstimatorNames).
inline constexpr const char* kPaperScenarios[] = {"circle", "eight", "payload", "encoder"};
inline constexpr const char* kExtraScenarios[] = {"quant1024", "quant4096", "quant16384", "delay2ms",  "enc1024",
                                                  "enc16384",  "torque20",  "offpath2m",  "eight_fast"};
bool is_paper_scenario(const std::string& scenario);
// The scenario applied to a base configuration.
host::AppConfig scenario_config(const host::AppConfig& base, const std::string& scenario);
// Every scenario × kinematic law × inner law, each with the base's gains (the PI's too: the one
// default of fw::DynamicGains; the study's sweep only reports which p would have been best).
std::vector<CaseSpec> make_cases(const host::AppConfig& base);
// Runs cases on `jobs` threads, printing "cases done / total" to stderr.
std::vector<CaseResult> run_cases(const std::vector<CaseSpec>& cases, int jobs, const char* what);

std::string metrics_csv(const std::vector<CaseResult>& r);
std::string metrics_markdown(const std::vector<CaseResult>& r);

// The options come from the command line (tools/cli.hpp). Returns the exit code.
int run_compare(const CompareOptions& opt);

}  // namespace ddmr::study
