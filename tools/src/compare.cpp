#include "ddmr/tools/compare.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <sstream>
#include <thread>

#include <sys/wait.h>

#include "ddmr/tools/yaml_reader.hpp"

namespace ddmr::tools {

namespace fs = std::filesystem;

namespace {
const fw::DynamicLaw kLaws[] = {fw::DynamicLaw::lsm, fw::DynamicLaw::tsm, fw::DynamicLaw::twotsm, fw::DynamicLaw::pi};
const fw::KinematicLaw kKins[] = {fw::KinematicLaw::pursuit, fw::KinematicLaw::kanayama};
const char* kScenarios[] = {"circle", "eight", "payload", "encoder"};

std::string fmt(const char* f, double v) {
    char b[64];
    std::snprintf(b, sizeof b, f, v);
    return b;
}
std::string law_label(fw::DynamicLaw l) {
    switch (l) {
        case fw::DynamicLaw::lsm: return "LSM";
        case fw::DynamicLaw::tsm: return "TSM";
        case fw::DynamicLaw::twotsm: return "2TSM";
        case fw::DynamicLaw::pi: return "PI";
    }
    return "?";
}
}  // namespace

AppConfig scenario_config(const AppConfig& base, const std::string& scenario) {
    AppConfig c = base;
    if (scenario == "circle") return c;
    if (scenario == "eight") {
        c.trajectory.type = TrajectoryType::eight;
        // The eight's own default start, relative to its start as the paper's is to the circle's
        // (resolve_initial_pose): 0.5 m behind and left of its centre, heading 15°.
        for (bool& g : c.initial_pose_given) g = false;
    } else if (scenario == "payload") {
        c.plant.payload_time_s = c.duration_s / 2.0;
        c.plant.payload_mass_factor = 1.5;
    } else if (scenario == "encoder") {
        c.sensors.counts_per_rev = 4096;
        c.sensors.feedback_delay_s = 0.002;
    } else {
        throw std::invalid_argument("unknown scenario " + scenario);
    }
    c.plant.initial_pose = c.cycle.initial_pose;
    return c;
}

std::vector<CaseSpec> make_cases(const AppConfig& base) {
    std::vector<CaseSpec> cases;
    for (const char* sc : kScenarios)
        for (fw::KinematicLaw k : kKins)
            for (fw::DynamicLaw d : kLaws) {
                CaseSpec s;
                s.scenario = sc;
                s.dynamic = d;
                s.kinematic = k;
                s.name = std::string(sc) + "-" + to_string(k) + "-" + to_string(d);
                s.config = scenario_config(base, sc);
                s.config.dynamic_law = d;
                s.config.kinematic_law = k;  // the PI gains are the base's (one default: fw::DynamicGains)
                cases.push_back(std::move(s));
            }
    return cases;
}

std::vector<CaseResult> run_cases(const std::vector<CaseSpec>& cases, int jobs, const char* what) {
    std::vector<CaseResult> results(cases.size());
    std::atomic<std::size_t> next{0}, done{0};
    std::mutex print;
    auto worker = [&] {
        for (;;) {
            const std::size_t i = next.fetch_add(1);
            if (i >= cases.size()) return;
            results[i].spec = cases[i];
            try {
                results[i].run = run(cases[i].config);
            } catch (const std::exception& e) {
                results[i].error = e.what();
            }
            const std::size_t d = done.fetch_add(1) + 1;
            std::lock_guard<std::mutex> lk(print);
            std::fprintf(stderr, "\r%s: %zu / %zu cases done", what, d, cases.size());
            if (d == cases.size()) std::fputc('\n', stderr);
        }
    };
    const int n = std::max(1, std::min<int>(jobs, static_cast<int>(cases.size())));
    std::vector<std::thread> pool;
    for (int t = 0; t < n; ++t) pool.emplace_back(worker);
    for (auto& t : pool) t.join();
    return results;
}

std::string metrics_csv(const std::vector<CaseResult>& rs) {
    std::ostringstream o;
    o << "case,scenario,kinematic,controller,state,rms_distance_m,max_distance_m,rms_ev_m_s,max_ev_m_s,rms_ew_rad_s,"
         "max_ew_rad_s,converge_v_s,converge_w_s,torque_tv_nm_s,peak_torque_nm,tsm_guard_hits,saturated_cycles,error\n";
    o.precision(9);
    for (const CaseResult& r : rs) {
        const fw::RunMetrics& m = r.run.metrics;
        o << r.spec.name << ',' << r.spec.scenario << ',' << to_string(r.spec.kinematic) << ','
          << to_string(r.spec.dynamic) << ',' << (r.error.empty() ? fw::to_string(r.run.state) : "error") << ','
          << m.rms_distance() << ',' << m.max_d << ',' << m.rms_ev() << ',' << m.max_ev << ',' << m.rms_ew() << ','
          << m.max_ew << ',' << m.last_violation_v_s << ',' << m.last_violation_w_s << ',' << m.tv_per_s() << ','
          << m.peak_torque_nm << ',' << m.guard_hits << ',' << m.saturated_cycles << ",\"" << r.error << "\"\n";
    }
    return o.str();
}

std::string metrics_markdown(const std::vector<CaseResult>& rs) {
    std::ostringstream o;
    std::string scen;
    for (const CaseResult& r : rs) {
        if (r.spec.scenario != scen) {
            scen = r.spec.scenario;
            o << "\n### Scenario: " << scen << "\n\n"
              << "| kinematic | controller | RMS dist [mm] | max dist [mm] | RMS v_e [mm/s] | max v_e [mm/s] | "
                 "RMS ω_e [mrad/s] | max ω_e [mrad/s] | conv. v / ω [s] | torque TV [Nm/s] | peak τ [Nm] | TSM guard |\n"
              << "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|\n";
        }
        const fw::RunMetrics& m = r.run.metrics;
        if (!r.error.empty()) {
            o << "| " << to_string(r.spec.kinematic) << " | " << law_label(r.spec.dynamic) << " | error: " << r.error
              << " |||||||||\n";
            continue;
        }
        o << "| " << to_string(r.spec.kinematic) << " | " << law_label(r.spec.dynamic) << " | "
          << fmt("%.3f", m.rms_distance() * 1e3) << " | " << fmt("%.3f", m.max_d * 1e3) << " | "
          << fmt("%.3f", m.rms_ev() * 1e3) << " | " << fmt("%.3f", m.max_ev * 1e3) << " | "
          << fmt("%.3f", m.rms_ew() * 1e3) << " | " << fmt("%.3f", m.max_ew * 1e3) << " | "
          << fmt("%.2f", m.last_violation_v_s) << " / " << fmt("%.2f", m.last_violation_w_s) << " | "
          << fmt("%.4g", m.tv_per_s()) << " | " << fmt("%.1f", m.peak_torque_nm) << " | "
          << (r.spec.dynamic == fw::DynamicLaw::tsm ? std::to_string(m.guard_hits) : std::string("–")) << " |\n";
    }
    return o.str();
}

namespace {

const CaseResult* find(const std::vector<CaseResult>& rs, const std::string& sc, fw::KinematicLaw k, fw::DynamicLaw d) {
    for (const CaseResult& r : rs)
        if (r.spec.scenario == sc && r.spec.kinematic == k && r.spec.dynamic == d && r.error.empty()) return &r;
    return nullptr;
}

std::string verdict(bool holds) { return holds ? "**holds**" : "**does not hold**"; }

std::string results_markdown(const AppConfig& base, const std::vector<CaseResult>& rs,
                             const std::vector<std::pair<double, CaseResult>>& sweep, double pi_p, bool figures) {
    std::ostringstream o;
    o << "# Results: the paper's claim, measured\n\n"
      << "Produced by `ddmr compare` (regenerate with `tools/update-results` whenever a controller changes).\n"
      << "Every case: " << base.duration_s << " s at " << base.rate_hz << " Hz in lock-step simulation, the paper robot "
      << "(Table 1, docs/paper-notes.md N2), disturbance ρ = sin(10t) + n, |n| ≤ 0.1 (N8), seed " << base.plant.seed
      << ", metrics after a " << base.cycle.transient_s << " s transient. Torque total variation (TV) is "
      << "Σ|Δτ|/T over both wheels: the chattering figure (N9).\n\n"
      << "The paper's claim (Section 5): its 2TSM controller tracks at least as well as LSM and TSM while its torque "
      << "is continuous and free of chattering.\n\n";

    o << "## Where the claim holds and where it does not\n\n";
    for (fw::KinematicLaw k : kKins) {
        const CaseResult* l = find(rs, "circle", k, fw::DynamicLaw::lsm);
        const CaseResult* t = find(rs, "circle", k, fw::DynamicLaw::tsm);
        const CaseResult* s = find(rs, "circle", k, fw::DynamicLaw::twotsm);
        if (!l || !t || !s) continue;
        const auto& L = l->run.metrics;
        const auto& T = t->run.metrics;
        const auto& S = s->run.metrics;
        o << "**Paper circle, " << to_string(k) << " law.**\n\n";
        o << "- Chattering: 2TSM torque TV " << fmt("%.4g", S.tv_per_s()) << " Nm/s against LSM "
          << fmt("%.4g", L.tv_per_s()) << " and TSM " << fmt("%.4g", T.tv_per_s()) << " Nm/s — "
          << fmt("%.0f", L.tv_per_s() / std::max(S.tv_per_s(), 1e-12)) << "× less than LSM. Continuous, "
          << "chattering-free torque: " << verdict(S.tv_per_s() < L.tv_per_s() / 100.0 && S.tv_per_s() < T.tv_per_s() / 100.0)
          << ".\n";
        o << "- Velocity tracking: RMS ω error 2TSM " << fmt("%.3g", S.rms_ew()) << " rad/s, LSM " << fmt("%.3g", L.rms_ew())
          << ", TSM " << fmt("%.3g", T.rms_ew()) << "; RMS v error 2TSM " << fmt("%.3g", S.rms_ev()) << " m/s, LSM "
          << fmt("%.3g", L.rms_ev()) << ", TSM " << fmt("%.3g", T.rms_ev()) << ". At least as good: "
          << verdict(S.rms_ew() <= L.rms_ew() && S.rms_ew() <= T.rms_ew() && S.rms_ev() <= L.rms_ev() && S.rms_ev() <= T.rms_ev())
          << ".\n";
        o << "- Position tracking: RMS distance error 2TSM " << fmt("%.4g", S.rms_distance() * 1e3) << " mm, LSM "
          << fmt("%.4g", L.rms_distance() * 1e3) << " mm, TSM " << fmt("%.4g", T.rms_distance() * 1e3)
          << " mm. At least as good: "
          << verdict(S.rms_distance() <= 1.05 * std::min(L.rms_distance(), T.rms_distance()) + 1e-5)
          << " (within 5 % or 0.01 mm of the better of the two).\n";
        if (k == fw::KinematicLaw::pursuit) {
            const double expected = base.trajectory.circle_speed_m_s / base.kinematic.K_v;
            o << "- The pursuit law (eq. 23) settles v_r/K_v = " << fmt("%.3f", expected)
              << " m behind the reference whatever the inner loop does (docs/paper-notes.md N6): measured "
              << fmt("%.4f", L.rms_distance()) << " / " << fmt("%.4f", T.rms_distance()) << " / "
              << fmt("%.4f", S.rms_distance()) << " m (LSM / TSM / 2TSM). Its distance error says nothing about the "
              << "inner loop; Figure 8 of the paper cannot separate the controllers for this reason.\n";
        }
        o << "- TSM's singularity (|e|^(−2/5) at e = 0, N7) was guarded on " << T.guard_hits << " of " << T.cycles
          << " cycles: the first-order terminal law lives at its singularity once it has converged.\n\n";
    }
    {
        const CaseResult* nom = find(rs, "circle", fw::KinematicLaw::kanayama, fw::DynamicLaw::twotsm);
        const CaseResult* pay = find(rs, "payload", fw::KinematicLaw::kanayama, fw::DynamicLaw::twotsm);
        const CaseResult* enc = find(rs, "encoder", fw::KinematicLaw::kanayama, fw::DynamicLaw::twotsm);
        const CaseResult* encl = find(rs, "encoder", fw::KinematicLaw::kanayama, fw::DynamicLaw::lsm);
        const CaseResult* pi = find(rs, "circle", fw::KinematicLaw::kanayama, fw::DynamicLaw::pi);
        const CaseResult* encpi = find(rs, "encoder", fw::KinematicLaw::kanayama, fw::DynamicLaw::pi);
        o << "**Beyond the paper (Kanayama law).**\n\n";
        if (nom && pay)
            o << "- Payload +50 % from mid-run, model unchanged: 2TSM RMS distance error "
              << fmt("%.4g", pay->run.metrics.rms_distance() * 1e3) << " mm against "
              << fmt("%.4g", nom->run.metrics.rms_distance() * 1e3) << " mm nominal ("
              << fmt("%.2f", pay->run.metrics.rms_distance() / std::max(nom->run.metrics.rms_distance(), 1e-12))
              << "×). Robust to the mismatch: " << verdict(pay->run.metrics.rms_distance() <= 2.0 * nom->run.metrics.rms_distance())
              << " (bound: 2× nominal).\n";
        if (nom && enc && encl)
            o << "- Real sensors (4096 counts/rev, 2 ms feedback delay): 2TSM torque TV rises from "
              << fmt("%.4g", nom->run.metrics.tv_per_s()) << " to " << fmt("%.4g", enc->run.metrics.tv_per_s())
              << " Nm/s: the q̈ estimate (N5) differentiates quantised velocities, and s contains ë. Still "
              << fmt("%.1f", encl->run.metrics.tv_per_s() / std::max(enc->run.metrics.tv_per_s(), 1e-12))
              << "× below LSM (" << fmt("%.4g", encl->run.metrics.tv_per_s())
              << " Nm/s). The paper's \"chattering free\" is a property of the ideal-sensor simulation; with encoders "
              << "the torque is continuous in law but noisy in practice. Chattering-free on real sensors: "
              << verdict(enc->run.metrics.tv_per_s() < encl->run.metrics.tv_per_s() / 100.0) << ".\n";
        if (nom && pi && encpi)
            o << "- The PI baseline (same cascade and model feed-forward, K_p = " << base.dynamic.pi_kp << ", K_i = " << base.dynamic.pi_ki
              << ") tracks the circle with " << fmt("%.4g", pi->run.metrics.rms_distance() * 1e3) << " mm RMS and "
              << fmt("%.4g", pi->run.metrics.tv_per_s()) << " Nm/s TV (ideal sensors), "
              << fmt("%.4g", encpi->run.metrics.rms_distance() * 1e3) << " mm and "
              << fmt("%.4g", encpi->run.metrics.tv_per_s()) << " Nm/s with encoders: what a user gets without sliding modes.\n";
        o << "\n";
    }

    o << "## PI baseline tuning\n\n"
      << "K_p = 2p, K_i = p² (a critically damped double pole at −p on the velocity-error dynamics "
      << "ë + K_p ė + K_i e = M⁻¹ρ). Swept on the paper circle with Kanayama's law, ideal and quantised encoders; "
      << "p = **" << pi_p << "** has the lowest RMS distance error with 4096-count encoders and 2 ms delay, "
      << "the realistic case — a higher p only amplifies the quantisation noise. The study runs the one default "
      << "(`dynamic.pi_kp` = " << base.dynamic.pi_kp << ", `pi_ki` = " << base.dynamic.pi_ki
      << ", fw::DynamicGains, as `ddmr run --controller pi`)"
      << (std::abs(base.dynamic.pi_kp - 2 * pi_p) < 1e-9 && std::abs(base.dynamic.pi_ki - pi_p * pi_p) < 1e-9
              ? ": that p."
              : ": **not the sweep's best p** — the default wants revisiting.")
      << "\n\n"
      << "| p [rad/s] | sensors | RMS dist [mm] | RMS ω_e [mrad/s] | torque TV [Nm/s] |\n|---:|---|---:|---:|---:|\n";
    for (const auto& [p, r] : sweep)
        o << "| " << p << " | " << r.spec.scenario << " | " << fmt("%.4f", r.run.metrics.rms_distance() * 1e3) << " | "
          << fmt("%.4f", r.run.metrics.rms_ew() * 1e3) << " | " << fmt("%.4g", r.run.metrics.tv_per_s()) << " |\n";

    if (figures) {
        o << "\n## Figures (paper circle)\n\n"
          << "The paper's Figures 5–9 for this reproduction (pursuit law, as the paper; the Kanayama versions beside them).\n\n";
        for (const char* k : {"pursuit", "kanayama"}) {
            o << "### " << k << " law\n\n";
            o << "![Fig. 5: torques](figures/fig5_torques_" << k << ".png)\n\n"
              << "![Fig. 6: angular position error](figures/fig6_angle_error_" << k << ".png)\n\n"
              << "![Fig. 7: angular velocity error](figures/fig7_omega_error_" << k << ".png)\n\n"
              << "![Fig. 8: distance to the reference](figures/fig8_distance_" << k << ".png)\n\n"
              << "![Fig. 9: path](figures/fig9_path_" << k << ".png)\n\n";
        }
        o << "### Overview per scenario\n\n";
        for (const char* s : kScenarios) o << "![" << s << "](figures/overview_" << s << ".png)\n\n";
    }
    o << "\n## All cases\n" << metrics_markdown(rs);
    return o.str();
}

void write_text(const fs::path& p, const std::string& s) {
    std::ofstream f(p);
    if (!f) throw std::runtime_error(p.string() + ": cannot write");
    f << s;
}

}  // namespace

int run_compare(const CompareOptions& opt) {
    AppConfig base;
    try {
        base = load_app_config(opt.config_file);
        if (opt.duration_s > 0.0) base.duration_s = opt.duration_s;
        if (base.backend != "sim") throw ConfigError(opt.config_file + ": backend must be sim for compare");
    } catch (const std::exception& e) {
        std::fprintf(stderr, "ddmr compare: %s\n", e.what());
        return 2;
    }
    const int jobs = opt.jobs > 0 ? opt.jobs : std::max(1u, std::thread::hardware_concurrency());
    const fs::path out(opt.out_dir);
    fs::create_directories(out / "cases");

    // 1. PI tuning sweep.
    const double ps[] = {5, 10, 20, 40, 80};
    std::vector<CaseSpec> sweep_cases;
    for (double p : ps)
        for (const char* sc : {"circle", "encoder"}) {
            CaseSpec s;
            s.scenario = sc;
            s.dynamic = fw::DynamicLaw::pi;
            s.kinematic = fw::KinematicLaw::kanayama;
            s.name = std::string("pi-sweep-") + sc + "-" + fmt("%g", p);
            s.config = scenario_config(base, sc);
            s.config.dynamic_law = fw::DynamicLaw::pi;
            s.config.kinematic_law = fw::KinematicLaw::kanayama;
            s.config.dynamic.pi_kp = 2 * p;
            s.config.dynamic.pi_ki = p * p;
            s.config.telemetry = false;
            sweep_cases.push_back(s);
        }
    const std::vector<CaseResult> sweep_res = run_cases(sweep_cases, jobs, "PI tuning");
    std::vector<std::pair<double, CaseResult>> sweep;
    double best_p = 10, best = 1e300;
    for (std::size_t i = 0; i < sweep_res.size(); ++i) {
        const double p = ps[i / 2];
        sweep.emplace_back(p, sweep_res[i]);
        if (sweep_res[i].spec.scenario == "encoder" && sweep_res[i].error.empty() &&
            sweep_res[i].run.state != fw::SupervisorState::fault && sweep_res[i].run.metrics.rms_distance() < best) {
            best = sweep_res[i].run.metrics.rms_distance();
            best_p = p;
        }
    }
    {
        std::ostringstream o;
        o << "p,scenario,kp,ki,rms_distance_m,rms_ew_rad_s,torque_tv_nm_s\n";
        for (const auto& [p, r] : sweep)
            o << p << ',' << r.spec.scenario << ',' << 2 * p << ',' << p * p << ',' << r.run.metrics.rms_distance() << ','
              << r.run.metrics.rms_ew() << ',' << r.run.metrics.tv_per_s() << '\n';
        write_text(out / "pi_tuning.csv", o.str());
    }

    // 2. The study.
    std::vector<CaseSpec> cases = make_cases(base);
    for (CaseSpec& c : cases) {
        c.config.out_dir = (out / "cases" / c.name).string();
        c.config.telemetry = true;
        // Full rate on the paper circle (Figures 5–9 show the LSM switching); overviews decimated.
        c.config.cycle.telemetry_every = c.scenario == "circle" ? 1 : 20;
    }
    const std::vector<CaseResult> rs = run_cases(cases, jobs, "compare");
    write_text(out / "metrics.csv", metrics_csv(rs));
    write_text(out / "metrics.md", "# Metrics\n" + metrics_markdown(rs));
    int failed = 0;
    for (const CaseResult& r : rs)
        if (!r.error.empty()) {
            std::fprintf(stderr, "ddmr compare: case %s failed: %s\n", r.spec.name.c_str(), r.error.c_str());
            ++failed;
        }

    // 3. Figures (Python + matplotlib; optional).
    bool have_figures = false;
    if (opt.figures) {
        // Debian's interpreter first: python3-matplotlib is installed for it (a python3 earlier on
        // PATH, e.g. a pyenv one, does not see Debian's packages).
        const std::string py = fs::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
        const std::string cmd = py + " '" + opt.plot_script + "' '" + out.string() + "'";
        const int rc = std::system(cmd.c_str());
        if (rc == 0) have_figures = true;
        else if (WIFEXITED(rc) && WEXITSTATUS(rc) == 3)
            std::fprintf(stderr, "ddmr compare: matplotlib is missing: the tables are written, figures are not. "
                                 "Install it (tools/setup, or apt-get install python3-matplotlib) and run\n"
                                 "  /usr/bin/python3 %s %s\n", opt.plot_script.c_str(), out.string().c_str());
        else std::fprintf(stderr, "ddmr compare: the figure script failed (exit %d)\n", rc);
    }
    write_text(out / "results.md", results_markdown(base, rs, sweep, best_p, have_figures));
    std::printf("ddmr compare: %zu cases (%d failed), PI tuned to p = %g; wrote %s/{metrics.csv,metrics.md,results.md%s}\n",
                rs.size(), failed, best_p, out.string().c_str(), have_figures ? ",figures/" : "");
    return failed ? 1 : 0;
}

}  // namespace ddmr::tools
