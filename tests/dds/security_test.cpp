// DDS Security's files (ddmr/dds/security.hpp, docs/ros2.md "Security"): `ddmr keys`' keystore
// (checked also by the openssl CLI, as SROS2 would make it), and each way the validation refuses
// one (missing file, a certificate of another CA, expired / not yet valid, a key that is not the
// certificate's, a document whose signature does not verify), with the file named; the
// configuration and the tools refuse them with exit 2 before anything is created.
#include <sys/stat.h>

#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "ddmr/dds/security.hpp"
#include "ddmr/host/app_config.hpp"
#include "ddmr/settings/yaml_reader.hpp"
#include "run_shell.hpp"
#include "text_file.hpp"

using namespace ddmr;
using test::run_shell;
namespace fs = std::filesystem;

using ddmr::test::slurp;

namespace {

const std::string kExe = DDMR_EXE;

// This process's folder (keystores hold private keys: removed at the end).
struct TempDir {
    fs::path p = fs::temp_directory_path() / ("ddmr-sec-test-" + std::to_string(getpid()));
    TempDir() {
        fs::remove_all(p);
        fs::create_directories(p);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(p, ec);
    }
};
fs::path temp_dir() {
    static const TempDir d;
    return d.p;
}

// One keystore per name, made once (key generation is the slow part).
fs::path keystore(const std::string& name, const std::string& ca_name = "ddmr") {
    const fs::path d = temp_dir() / name;
    if (!fs::exists(d)) {
        dds::Settings s;
        s.domain_id = 7;
        dds::KeystoreSpec k = dds::default_keystore(d.string(), s, std::time(nullptr), 30);
        k.ca_name = ca_name;
        dds::create_keystore(k);
    }
    return d;
}

dds::SecuritySettings sec(const fs::path& ks, const std::string& enclave) {
    dds::SecuritySettings s;
    s.keystore = ks.string();
    s.enclave = enclave;
    return s;
}

bool contains(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

const std::time_t kDay = 86400;

}  // namespace

TEST(DdsSecurity, KeystoreHasSros2LayoutAndValidates) {
    const fs::path ks = keystore("a");
    for (const char* f :
         {"public/identity_ca.cert.pem", "public/permissions_ca.cert.pem", "private/identity_ca.key.pem",
          "private/permissions_ca.key.pem", "enclaves/governance.p7s", "enclaves/governance.xml"})
        EXPECT_TRUE(fs::is_regular_file(ks / f)) << f;
    for (const char* e : {"firmware", "operator", "planner", "viewer"}) {
        const fs::path d = ks / "enclaves" / "ddmr" / e;
        for (const char* f : {"cert.pem", "key.pem", "permissions.p7s", "permissions.xml", "governance.p7s",
                              "identity_ca.cert.pem", "permissions_ca.cert.pem"})
            EXPECT_TRUE(fs::is_regular_file(d / f)) << d / f;  // the symlinks resolve
        EXPECT_EQ(fs::status(d / "key.pem").permissions() & fs::perms::others_all, fs::perms::none);
        EXPECT_EQ(dds::check_security(sec(ks, std::string("/ddmr/") + e), std::time(nullptr)), "");
    }
    EXPECT_EQ(fs::status(ks / "private" / "identity_ca.key.pem").permissions() &
                  (fs::perms::group_all | fs::perms::others_all),
              fs::perms::none);
    // The permissions say what the issue asks: the planner publishes cmd_vel and path, not command.
    const std::string planner = slurp(ks / "enclaves/ddmr/planner/permissions.xml");
    EXPECT_TRUE(contains(planner, "<subject_name>CN=/ddmr/planner</subject_name>"));
    const std::string pub =
        planner.substr(planner.find("<publish>"), planner.find("</publish>") - planner.find("<publish>"));
    EXPECT_TRUE(contains(pub, "<topic>rt/cmd_vel</topic>"));
    EXPECT_TRUE(contains(pub, "<topic>rt/path</topic>"));
    EXPECT_FALSE(contains(pub, "rt/command"));
    EXPECT_FALSE(contains(slurp(ks / "enclaves/ddmr/viewer/permissions.xml"), "<publish>"));
    const std::string gov = slurp(ks / "enclaves/governance.xml");
    EXPECT_TRUE(contains(gov, "<allow_unauthenticated_participants>false</allow_unauthenticated_participants>"));
    EXPECT_TRUE(contains(gov, "<topic_expression>rt/cmd_vel</topic_expression>"));
    EXPECT_TRUE(contains(gov, "<domains><id>7</id></domains>"));
}

TEST(DdsSecurity, OpensslCliAcceptsTheKeystore) {
    // The openssl CLI (what SROS2's documents are made and checked with) agrees with our files.
    const fs::path ks = keystore("a");
    const std::string e = (ks / "enclaves/ddmr/operator").string();
    auto r = run_shell("openssl verify -CAfile " + (ks / "public/identity_ca.cert.pem").string() + " " + e +
                       "/cert.pem 2>&1");
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(contains(r.out, "OK")) << r.out;
    r = run_shell("openssl smime -verify -text -in " + e + "/permissions.p7s -CAfile " +
                  (ks / "public/permissions_ca.cert.pem").string() + " 2>&1");
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(contains(r.out, "<grant name=\"/ddmr/operator\">")) << r.out;
    r = run_shell("openssl x509 -noout -subject -in " + e + "/cert.pem");
    EXPECT_TRUE(contains(r.out, "CN = /ddmr/operator")) << r.out;
}

TEST(DdsSecurity, RefusesToOverwrite) {
    const fs::path ks = keystore("a");
    const std::string before = slurp(ks / "public/identity_ca.cert.pem");
    dds::Settings s;
    EXPECT_THROW(dds::create_keystore(dds::default_keystore(ks.string(), s, std::time(nullptr), 1)), dds::KeysError);
    EXPECT_EQ(slurp(ks / "public/identity_ca.cert.pem"), before);
    const auto r = run_shell(kExe + " keys " + ks.string() + " 2>&1");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "exists")) << r.out;
    EXPECT_EQ(slurp(ks / "public/identity_ca.cert.pem"), before);
}

TEST(DdsSecurity, MissingFileNamed) {
    const fs::path ks = temp_dir() / "missing";
    fs::copy(keystore("a"), ks, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    fs::remove(ks / "enclaves/ddmr/planner/permissions.p7s");
    const std::string why = dds::check_security(sec(ks, "/ddmr/planner"), std::time(nullptr));
    EXPECT_TRUE(contains(why, (ks / "enclaves/ddmr/planner/permissions.p7s").string())) << why;
    EXPECT_TRUE(contains(why, "No such file")) << why;
    // An enclave the keystore does not have: its certificate is named.
    const std::string why2 = dds::check_security(sec(ks, "/ddmr/nobody"), std::time(nullptr));
    EXPECT_TRUE(contains(why2, "enclaves/ddmr/nobody/cert.pem: No such file")) << why2;
}

TEST(DdsSecurity, UnreadableOrGarbageNamed) {
    // A folder where a file should be; a file that is not PEM. (The tests run as root here, so a
    // mode-000 file would still be readable: a folder stands in for "cannot be read".)
    const fs::path d = temp_dir() / "notafile.pem";
    fs::create_directories(d);
    EXPECT_EQ(dds::check_readable(d.string()), d.string() + ": not a regular file");
    const fs::path g = temp_dir() / "garbage.pem";
    std::ofstream(g) << "hello\n";
    const std::string why = dds::check_certificate((keystore("a") / "public/identity_ca.cert.pem").string(), g.string(),
                                                   std::time(nullptr));
    EXPECT_TRUE(contains(why, g.string() + ": not a PEM certificate")) << why;
    const std::string why2 =
        dds::check_private_key((keystore("a") / "enclaves/ddmr/planner/cert.pem").string(), g.string());
    EXPECT_TRUE(contains(why2, g.string() + ": not an unencrypted PEM private key")) << why2;
}

TEST(DdsSecurity, CertificateOfAnotherCaRefused) {
    const fs::path a = keystore("a"), b = keystore("b", "intruder");
    const std::string cert = (b / "enclaves/ddmr/planner/cert.pem").string();
    const std::string why =
        dds::check_certificate((a / "public/identity_ca.cert.pem").string(), cert, std::time(nullptr));
    EXPECT_TRUE(
        contains(why, cert + ": certificate does not chain to the CA " + (a / "public/identity_ca.cert.pem").string()))
        << why;
    // The same through the keystore: b's planner put into a's keystore.
    const fs::path ks = temp_dir() / "mixed";
    fs::copy(a, ks, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    fs::copy_file(cert, ks / "enclaves/ddmr/planner/cert.pem", fs::copy_options::overwrite_existing);
    const std::string why2 = dds::check_security(sec(ks, "/ddmr/planner"), std::time(nullptr));
    EXPECT_TRUE(contains(why2, "enclaves/ddmr/planner/cert.pem: certificate does not chain to the CA")) << why2;
}

TEST(DdsSecurity, ExpiredAndNotYetValidRefused) {
    const fs::path a = keystore("a");
    const std::string ca = (a / "public/identity_ca.cert.pem").string();
    const std::string cert = (a / "enclaves/ddmr/firmware/cert.pem").string();
    const std::time_t now = std::time(nullptr);
    // The keystore is valid 30 days: in 31 days the CA (checked first, from the root) has expired.
    std::string why = dds::check_certificate(ca, cert, now + 31 * kDay);
    EXPECT_TRUE(contains(why, ca + ": the CA certificate has expired (valid until ")) << why;
    why = dds::check_certificate(ca, cert, now - kDay);
    EXPECT_TRUE(contains(why, "certificate is not yet valid (valid from ")) << why;
    // A leaf of its own, 1 day, signed by the keystore's CA with the openssl CLI: expired tomorrow
    // + 1 while the CA still holds; not yet valid 30 s before it was made.
    const fs::path leaf = temp_dir() / "leaf";
    fs::create_directories(leaf);
    const std::string L = leaf.string();
    const auto r = run_shell("cd " + L +
                             " && openssl ecparam -name prime256v1 -genkey -noout -out k.pem 2>&1 && "
                             "openssl req -new -key k.pem -subj /CN=shortlived -out r.csr 2>&1 && "
                             "openssl x509 -req -in r.csr -CA " +
                             ca + " -CAkey " + (a / "private/identity_ca.key.pem").string() +
                             " -CAcreateserial -days 1 -out c.pem 2>&1");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(dds::check_certificate(ca, L + "/c.pem", now + 60), "");
    why = dds::check_certificate(ca, L + "/c.pem", now + 2 * kDay);
    EXPECT_TRUE(contains(why, L + "/c.pem: certificate has expired (valid until ")) << why;
    why = dds::check_certificate(ca, L + "/c.pem", now - 30);
    EXPECT_TRUE(contains(why, L + "/c.pem: certificate is not yet valid")) << why;
    // The permissions document's signer (the permissions CA) expired: refused too.
    why = dds::check_signed_document((a / "public/permissions_ca.cert.pem").string(),
                                     (a / "enclaves/governance.p7s").string(), now + 31 * kDay);
    EXPECT_TRUE(contains(why, "governance.p7s: the signature does not verify")) << why;
}

TEST(DdsSecurity, KeyOfAnotherIdentityRefused) {
    const fs::path a = keystore("a");
    const std::string cert = (a / "enclaves/ddmr/planner/cert.pem").string();
    const std::string key = (a / "enclaves/ddmr/operator/key.pem").string();
    EXPECT_EQ(dds::check_private_key(cert, (a / "enclaves/ddmr/planner/key.pem").string()), "");
    EXPECT_EQ(dds::check_private_key(cert, key), key + ": the private key does not match the certificate " + cert);
}

TEST(DdsSecurity, TamperedOrForeignSignedDocumentRefused) {
    const fs::path a = keystore("a"), b = keystore("b", "intruder");
    const std::string pca = (a / "public/permissions_ca.cert.pem").string();
    // One word changed in the signed text (the planner gives itself the operator's command topic).
    const fs::path t = temp_dir() / "tampered.p7s";
    std::string doc = slurp(a / "enclaves/ddmr/planner/permissions.p7s");
    const auto at = doc.find("<topic>rt/cmd_vel</topic>");
    ASSERT_NE(at, std::string::npos);
    doc.replace(at, 25, "<topic>rt/command</topic>");
    std::ofstream(t, std::ios::binary) << doc;
    EXPECT_EQ(
        dds::check_signed_document(pca, (a / "enclaves/ddmr/planner/permissions.p7s").string(), std::time(nullptr)),
        "");
    std::string why = dds::check_signed_document(pca, t.string(), std::time(nullptr));
    EXPECT_TRUE(contains(why, t.string() + ": the signature does not verify against the permissions CA " + pca)) << why;
    // Signed by another permissions CA.
    const std::string foreign = (b / "enclaves/governance.p7s").string();
    why = dds::check_signed_document(pca, foreign, std::time(nullptr));
    EXPECT_TRUE(contains(why, foreign + ": the signature does not verify")) << why;
    // Not S/MIME at all.
    why = dds::check_signed_document(pca, (a / "enclaves/governance.xml").string(), std::time(nullptr));
    EXPECT_TRUE(contains(why, "governance.xml: not an S/MIME signed document")) << why;
}

TEST(DdsSecurity, ConfigurationRefusesBadKeystore) {
    const fs::path ks = temp_dir() / "cfgbad";
    fs::copy(keystore("a"), ks, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    fs::copy_file(keystore("a") / "enclaves/ddmr/viewer/key.pem", ks / "enclaves/ddmr/firmware/key.pem",
                  fs::copy_options::overwrite_existing);
    const fs::path cfg = temp_dir() / "bad.yaml";
    std::ofstream(cfg) << "dds:\n  domain_id: 7\n  security:\n    keystore: " << ks.string()
                       << "\n    enclave: /ddmr/firmware\n";
    try {
        host::load_app_config(cfg.string());
        FAIL() << "no ConfigError";
    } catch (const settings::ConfigError& e) {
        EXPECT_TRUE(contains(e.what(), "dds.security: " + (ks / "enclaves/ddmr/firmware/key.pem").string() +
                                           ": the private key does not match the certificate"))
            << e.what();
    }
    const fs::path ok = temp_dir() / "ok.yaml";
    std::ofstream(ok) << "dds:\n  domain_id: 7\n  security:\n    keystore: " << keystore("a").string()
                      << "\n    enclave: /ddmr/firmware\n";
    EXPECT_EQ(host::load_app_config(ok.string()).dds.security.enclave, "/ddmr/firmware");
    const fs::path noks = temp_dir() / "noks.yaml";
    std::ofstream(noks) << "dds:\n  security:\n    enclave: /ddmr/firmware\n";
    EXPECT_THROW(host::load_app_config(noks.string()), settings::ConfigError);
    const fs::path nokspd = temp_dir() / "nokspd.yaml";
    std::ofstream(nokspd) << "dds:\n  security:\n    plugin_dir: /usr/lib\n";
    try {
        host::load_app_config(nokspd.string());
        ADD_FAILURE() << "plugin_dir without a keystore accepted";
    } catch (const settings::ConfigError& e) {
        EXPECT_TRUE(contains(e.what(), "dds.security.plugin_dir is set but dds.security.keystore is not")) << e.what();
    }
    const fs::path badenc = temp_dir() / "badenc.yaml";
    std::ofstream(badenc) << "dds:\n  security:\n    keystore: " << keystore("a").string()
                          << "\n    enclave: ddmr/../x\n";
    EXPECT_THROW(host::load_app_config(badenc.string()), settings::ConfigError);
    // `ddmr run` on it: exit 2, the file named, nothing started (no summary, no output folder).
    const fs::path out = temp_dir() / "run-out";
    const auto r = run_shell(kExe + " run --config " + cfg.string() + " --out " + out.string() + " 2>&1");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "key.pem: the private key does not match")) << r.out;
    EXPECT_FALSE(fs::exists(out));
}

TEST(DdsSecurity, ToolsRefuseBadKeystoreBeforeSending) {
    const fs::path a = keystore("a"), b = keystore("b", "intruder");
    const fs::path ks = temp_dir() / "toolbad";
    fs::copy(a, ks, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    fs::copy_file(b / "enclaves/ddmr/planner/cert.pem", ks / "enclaves/ddmr/planner/cert.pem",
                  fs::copy_options::overwrite_existing);
    auto r = run_shell(kExe + " teleop --domain 174 --keystore " + ks.string() +
                       " --enclave /ddmr/planner --v 0.1 --duration 0.1 2>&1");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "planner/cert.pem: certificate does not chain to the CA")) << r.out;
    EXPECT_FALSE(contains(r.out, "commands on")) << r.out;  // nothing was published
    r = run_shell(kExe + " echo odom --domain 174 --enclave /ddmr/viewer 2>&1");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "--enclave needs --keystore")) << r.out;
}

TEST(DdsSecurity, DocumentsMustNameTheDomain) {
    const fs::path a = keystore("a");  // domain 7
    EXPECT_EQ(dds::check_security(sec(a, "/ddmr/planner"), std::time(nullptr), 7u), "");
    const std::string why = dds::check_security(sec(a, "/ddmr/planner"), std::time(nullptr), 8u);
    EXPECT_EQ(why, (a / "enclaves/ddmr/planner/governance.p7s").lexically_normal().string() +
                       ": names no rule for DDS domain 8 (dds.domain_id; `ddmr keys --domain`)");
    // SROS2's default governance names a range.
    const std::string sros2 =
        "<domains>\n  <id_range>\n    <min>0</min>\n    <max>230</max>\n  </id_range>\n</domains>";
    EXPECT_TRUE(dds::names_domain(sros2, 0));
    EXPECT_TRUE(dds::names_domain(sros2, 230));
    EXPECT_FALSE(dds::names_domain(sros2, 231));
    EXPECT_TRUE(dds::names_domain("<domains><id_range><min>5</min></id_range></domains>", 200));
    EXPECT_FALSE(dds::names_domain("<domains><id>3</id><id>4</id></domains>", 5));
    EXPECT_TRUE(dds::names_domain("<domains><id>3</id><id> 5 </id></domains>", 5));
    EXPECT_FALSE(dds::names_domain("<id>5</id>", 5));  // outside <domains>
    // A plugin folder without the plugins.
    dds::SecuritySettings p = sec(a, "/ddmr/planner");
    p.plugin_dir = temp_dir().string();
    EXPECT_EQ(
        dds::check_security(p, std::time(nullptr), 7u),
        "dds.security.plugin_dir: " + temp_dir().string() + "/libdds_security_auth.so: No such file or directory");
    // The tools: exit 2 before anything is created.
    const auto r = run_shell(kExe + " echo odom --domain 8 --keystore " + a.string() + " --enclave /ddmr/viewer 2>&1");
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "names no rule for DDS domain 8")) << r.out;
}

TEST(DdsSecurity, PermissiveGovernanceIsNotSecurity) {
    // A governance signed by the right CA but leaving the commands open is refused (a keystore is
    // what lifts the loopback-only rule: it must protect what commands the robot).
    const fs::path a = keystore("a");  // domain 7, topics rt/cmd_vel, rt/path, rt/command
    dds::Settings s;
    s.domain_id = 7;
    const std::vector<std::string> cmds = dds::command_topics(s);
    ASSERT_EQ(cmds, (std::vector<std::string>{"rt/cmd_vel", "rt/path", "rt/command"}));
    s.ns = "robot1";
    EXPECT_EQ(dds::command_topics(s)[0], "rt/robot1/cmd_vel");
    const std::string gov = slurp(a / "enclaves/governance.xml");
    EXPECT_EQ(dds::governance_problem(gov, 7, cmds), "");
    EXPECT_EQ(dds::check_security(sec(a, "/ddmr/firmware"), std::time(nullptr), 7u, cmds), "");
    // SROS2's default governance (one rule for every topic) passes.
    const std::string sros2 =
        "<dds><domain_access_rules><domain_rule><domains><id_range><min>0</min><max>230</max></id_range></domains>"
        "<allow_unauthenticated_participants>false</allow_unauthenticated_participants>"
        "<enable_join_access_control>true</enable_join_access_control><topic_access_rules><topic_rule>"
        "<topic_expression>*</topic_expression><enable_write_access_control>true</enable_write_access_control>"
        "<metadata_protection_kind>ENCRYPT</metadata_protection_kind><data_protection_kind>ENCRYPT</"
        "data_protection_kind>"
        "</topic_rule></topic_access_rules></domain_rule></domain_access_rules></dds>";
    EXPECT_EQ(dds::governance_problem(sros2, 7, cmds), "");
    const auto flipped = [&gov](const std::string& from, const std::string& to) {
        std::string g = gov;
        const auto at = g.find(from);
        EXPECT_NE(at, std::string::npos) << from;
        if (at != std::string::npos) g.replace(at, from.size(), to);
        return g;
    };
    EXPECT_TRUE(contains(
        dds::governance_problem(
            flipped("<allow_unauthenticated_participants>false", "<allow_unauthenticated_participants>true"), 7, cmds),
        "allow_unauthenticated_participants"));
    EXPECT_TRUE(contains(dds::governance_problem(
                             flipped("<enable_join_access_control>true", "<enable_join_access_control>false"), 7, cmds),
                         "enable_join_access_control"));
    // The first rule matching rt/cmd_vel is its own: write access control off there opens it.
    std::string g = gov;
    const auto r0 = g.find("<topic_expression>rt/cmd_vel</topic_expression>");
    ASSERT_NE(r0, std::string::npos);
    const auto w = g.find("<enable_write_access_control>true", r0);
    g.replace(w, 33, "<enable_write_access_control>false");
    EXPECT_TRUE(contains(dds::governance_problem(g, 7, cmds),
                         "topic rule for rt/cmd_vel does not set enable_write_access_control"))
        << dds::governance_problem(g, 7, cmds);
    g = gov;
    const auto dp = g.find("<data_protection_kind>ENCRYPT", g.find("<topic_expression>rt/command</topic_expression>"));
    g.replace(dp, 29, "<data_protection_kind>NONE");
    EXPECT_TRUE(contains(dds::governance_problem(g, 7, cmds), "rt/command does not set data_protection_kind ENCRYPT"));
    // A catch-all rule in front of the command topics' rules decides for them.
    g = sros2;
    g.replace(g.find("<enable_write_access_control>true"), 33, "<enable_write_access_control>false");
    EXPECT_TRUE(contains(dds::governance_problem(g, 7, cmds), "rt/cmd_vel does not set enable_write_access_control"));
    EXPECT_EQ(dds::governance_problem(sros2, 231, cmds), "no domain rule names domain 231");
    EXPECT_TRUE(contains(dds::governance_problem(flipped("<topic_expression>*</topic_expression>",
                                                         "<topic_expression>rt/odom</topic_expression>"),
                                                 7, {"rt/other_cmd"}),
                         "no topic rule matches rt/other_cmd"));
    // Signed by the keystore's own permissions CA, through check_security: refused, the file named.
    const fs::path ks = temp_dir() / "permissive";
    fs::copy(a, ks, fs::copy_options::recursive | fs::copy_options::copy_symlinks);
    const fs::path open_gov = ks / "enclaves/governance.xml";
    fs::remove(open_gov);
    std::ofstream(open_gov) << flipped("<allow_unauthenticated_participants>false",
                                       "<allow_unauthenticated_participants>true");
    fs::remove(ks / "enclaves/governance.p7s");
    const auto r = run_shell("openssl smime -sign -text -in " + open_gov.string() + " -out " +
                             (ks / "enclaves/governance.p7s").string() + " -signer " +
                             (ks / "public/permissions_ca.cert.pem").string() + " -inkey " +
                             (ks / "private/permissions_ca.key.pem").string() + " 2>&1");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(dds::check_security(sec(ks, "/ddmr/firmware"), std::time(nullptr), 7u), "");  // signature and chain fine
    const std::string why = dds::check_security(sec(ks, "/ddmr/firmware"), std::time(nullptr), 7u, cmds);
    EXPECT_TRUE(
        contains(why, "governance.p7s: the rule of domain 7 does not set allow_unauthenticated_participants false"))
        << why;
    // The configuration with that keystore and another interface: refused, not "security on".
    const fs::path cfg = temp_dir() / "permissive.yaml";
    std::ofstream(cfg) << "dds:\n  domain_id: 7\n  security:\n    keystore: " << ks.string()
                       << "\n    enclave: /ddmr/firmware\n";
    EXPECT_THROW(host::load_app_config(cfg.string()), settings::ConfigError);
}

TEST(DdsSecurity, OverlongDomainIdsDoNotThrow) {
    EXPECT_FALSE(dds::names_domain("<domains><id>99999999999999999999999</id></domains>", 7));
    EXPECT_FALSE(dds::names_domain("<domains><id_range><min>99999999999999999999999</min></id_range></domains>", 7));
    EXPECT_TRUE(dds::names_domain("<domains><id_range><max>99999999999999999999999</max></id_range></domains>", 7));
}

TEST(DdsSecurity, KeysTrailingSlashPrivateFilesAndNamespace) {
    // `ddmr keys DIR/` makes DIR; the private keys are 0600 from their creation (the folder it is
    // built in is the owner's alone until the rename); a namespace the topics cannot hold is refused.
    const fs::path ks = temp_dir() / "slash";
    auto r = run_shell(kExe + " keys " + ks.string() + "/ 2>&1");
    ASSERT_EQ(r.code, 0) << r.out;
    struct stat st {};
    ASSERT_EQ(::stat((ks / "enclaves/ddmr/planner/key.pem").c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u);
    ASSERT_EQ(::stat(ks.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0755u);
    EXPECT_EQ(dds::check_security(sec(ks, "/ddmr/planner"), std::time(nullptr), 0u), "");
    for (const char* ns : {"/robot1", "robot1/", "a//b", "'*'", "'a<b'"}) {
        const fs::path d = temp_dir() / "badns";
        r = run_shell(kExe + " keys " + d.string() + " --namespace " + ns + " 2>&1");
        EXPECT_EQ(r.code, 2) << ns << ": " << r.out;
        EXPECT_TRUE(contains(r.out, "--namespace")) << r.out;
        EXPECT_FALSE(fs::exists(d)) << ns;
    }
}
