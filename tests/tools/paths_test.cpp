// The configuration search order (host/paths.hpp; docs/deploy.md, "Where ddmr looks for its
// files"): the including file's folder, then the system folder (/etc/ddmr, DDMR_SYSCONF_DIR),
// then the shipped configurations; what is found but unreadable is an error naming it, never
// passed over. A temporary layout of three folders, each holding a different paper.yaml.
#include <sys/stat.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "ddmr/host/app_config.hpp"
#include "ddmr/host/paths.hpp"
#include "ddmr/settings/yaml_reader.hpp"

using namespace ddmr;
namespace fs = std::filesystem;

namespace {
struct ConfigSearchLayout : ::testing::Test {
    fs::path root, inc, etc, share;
    host::ConfigSearch search;
    void SetUp() override {
        root = fs::temp_directory_path() / ("ddmr-paths-" + std::to_string(::getpid()) + "-" +
                                            ::testing::UnitTest::GetInstance()->current_test_info()->name());
        fs::remove_all(root);
        inc = root / "robot";
        etc = root / "etc-ddmr";
        share = root / "share-ddmr-config";
        for (const fs::path& d : {inc, etc, share}) fs::create_directories(d);
        search = {etc.string(), share.string()};
    }
    void TearDown() override {
        std::error_code ec;
        fs::permissions(etc, fs::perms::owner_all, fs::perm_options::add, ec);
        fs::remove_all(root, ec);
    }
    static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
    std::string error_of(const std::string& name) {
        try {
            host::resolve_config_file(name, inc.string(), search);
        } catch (const settings::ConfigError& e) {
            return e.what();
        }
        return "";
    }
};
}  // namespace

TEST_F(ConfigSearchLayout, IncludingFolderThenSysconfThenShipped) {
    write(share / "paper.yaml", "loop: {duration_s: 3}\n");
    EXPECT_EQ(host::resolve_config_file("paper.yaml", inc.string(), search), (share / "paper.yaml").string());
    write(etc / "paper.yaml", "loop: {duration_s: 2}\n");
    EXPECT_EQ(host::resolve_config_file("paper.yaml", inc.string(), search), (etc / "paper.yaml").string());
    write(inc / "paper.yaml", "loop: {duration_s: 1}\n");
    EXPECT_EQ(host::resolve_config_file("paper.yaml", inc.string(), search), (inc / "paper.yaml").string());
    // An absolute name is taken as it is, whatever the folders hold.
    EXPECT_EQ(host::resolve_config_file((share / "paper.yaml").string(), inc.string(), search),
              (share / "paper.yaml").string());
}

TEST_F(ConfigSearchLayout, NotFoundNamesEveryPathTried) {
    const std::string e = error_of("robot.yaml");
    EXPECT_NE(e.find("robot.yaml: cannot open the configuration file: no such file"), std::string::npos) << e;
    for (const fs::path& d : {inc, etc, share}) EXPECT_NE(e.find((d / "robot.yaml").string()), std::string::npos) << e;
}

TEST_F(ConfigSearchLayout, UnusableSysconfFileIsAnErrorNotSkipped) {
    write(share / "paper.yaml", "loop: {duration_s: 3}\n");
    fs::create_directories(etc / "paper.yaml");  // a folder where the file belongs
    std::string e = error_of("paper.yaml");
    EXPECT_NE(e.find((etc / "paper.yaml").string() + ": not a regular file"), std::string::npos) << e;
    fs::remove(etc / "paper.yaml");
    fs::create_symlink(etc / "nothing.yaml", etc / "paper.yaml");
    e = error_of("paper.yaml");
    EXPECT_NE(e.find((etc / "paper.yaml").string() + ": a link to nothing"), std::string::npos) << e;
}

TEST_F(ConfigSearchLayout, UnreadableSysconfFileIsNamed) {
    if (::geteuid() == 0) GTEST_SKIP() << "root reads a mode-000 file; tests/install/install-run checks it as nobody";
    write(etc / "paper.yaml", "loop: {duration_s: 2}\n");
    fs::permissions(etc / "paper.yaml", fs::perms::none);
    const std::string e = error_of("paper.yaml");
    EXPECT_NE(e.find((etc / "paper.yaml").string() + ": cannot read the configuration file: Permission denied"),
              std::string::npos)
        << e;
}

// Through load_app_config: the top file from the working directory's view, its `base:` from the
// including file's folder, else from DDMR_SYSCONF_DIR; the values say which file was read.
TEST_F(ConfigSearchLayout, BaseChainFollowsTheOrder) {
    write(etc / "common.yaml", "loop: {duration_s: 2, rate_hz: 500}\n");
    write(inc / "robot.yaml", "base: common.yaml\nloop: {duration_s: 7}\n");
    ::setenv("DDMR_SYSCONF_DIR", etc.c_str(), 1);
    host::AppConfig c = host::load_app_config((inc / "robot.yaml").string());
    EXPECT_DOUBLE_EQ(c.duration_s, 7.0);
    EXPECT_DOUBLE_EQ(c.rate_hz, 500.0);                    // from etc/common.yaml
    write(inc / "common.yaml", "loop: {rate_hz: 250}\n");  // next to the including file: wins
    c = host::load_app_config((inc / "robot.yaml").string());
    EXPECT_DOUBLE_EQ(c.rate_hz, 250.0);
    // The top file by a bare name: not in the working directory, found in DDMR_SYSCONF_DIR.
    write(etc / "top.yaml", "loop: {duration_s: 4}\n");
    c = host::load_app_config("top.yaml");
    EXPECT_DOUBLE_EQ(c.duration_s, 4.0);
    // A missing base names the including file and every path tried.
    write(inc / "bad.yaml", "base: absent.yaml\n");
    try {
        host::load_app_config((inc / "bad.yaml").string());
        ADD_FAILURE() << "no error";
    } catch (const settings::ConfigError& e) {
        const std::string w = e.what();
        EXPECT_NE(w.find((inc / "bad.yaml").string() + ": base = 'absent.yaml'"), std::string::npos) << w;
        EXPECT_NE(w.find((etc / "absent.yaml").string()), std::string::npos) << w;
    }
    ::unsetenv("DDMR_SYSCONF_DIR");
}

TEST_F(ConfigSearchLayout, OutputDirMustBeWritable) {
    write(root / "plain-file", "x");
    try {
        host::check_output_dir((root / "plain-file" / "run").string());
        ADD_FAILURE() << "no error";
    } catch (const settings::ConfigError& e) {
        EXPECT_NE(
            std::string(e.what()).find("output.dir = '" + (root / "plain-file" / "run").string() + "': cannot create"),
            std::string::npos)
            << e.what();
    }
    host::check_output_dir((root / "new" / "run").string());  // creatable: accepted, nothing created
    EXPECT_FALSE(fs::exists(root / "new"));
    fs::create_directories(root / "old");
    host::check_output_dir((root / "old").string());  // exists: accepted, nothing left in it
    EXPECT_TRUE(fs::is_empty(root / "old"));
    try {
        host::check_output_dir((root / "plain-file").string());
        ADD_FAILURE() << "no error";
    } catch (const settings::ConfigError& e) {
        EXPECT_NE(std::string(e.what()).find("': not a folder"), std::string::npos) << e.what();
    }
}

TEST(Version, NamesVersionAndRevision) {
    const std::string v = host::version_string();
    EXPECT_EQ(v.rfind("ddmr 0.", 0), 0u) << v;
    EXPECT_NE(v.find(" (git "), std::string::npos) << v;
}
