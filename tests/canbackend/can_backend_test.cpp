// The factory's checks that need no CAN stack: the bus budget (docs/can-protocols.md §3 numbers),
// the refusal with its numbers, the odrive mapping, and the clear errors of opening a link that
// is not there (this host has no AF_CAN; inside UML the interface is missing).
#include <gtest/gtest.h>

#include <string>

#include "ddmr/cia402/descriptor.hpp"
#include "ddmr/cia402/driver.hpp"
#include "ddmr/drivers/can_backend.hpp"
#include "ddmr/odrive/descriptor.hpp"
#include "ddmr/socketcan/socketcan_bus.hpp"

using namespace ddmr::drivers;

using ddmr::odrive::OdriveCanSettings;

namespace {
OdriveCanSettings& od(CanBackendConfig& c) { return settings_of<OdriveCanSettings>(c); }
CanBackendConfig odrive_pair(std::uint32_t bitrate, double heartbeat_hz) {
    CanBackendConfig c = ddmr::odrive::odrive_can_config();
    c.interface = "ddmrnocan0";
    c.bitrate_bit_s = bitrate;
    c.is_virtual = true;
    od(c).wheel[0].node_id = 0;
    od(c).wheel[0].direction = +1;
    od(c).wheel[1].node_id = 1;
    od(c).wheel[1].direction = -1;
    od(c).odrive.encoder_rate_hz = 1000.0;
    od(c).odrive.heartbeat_rate_hz = heartbeat_hz;
    od(c).odrive.heartbeat_timeout_s = 0.35;
    return c;
}
std::string what_of(const CanBackendConfig& c, double rate) {
    try {
        (void)make_can_wheel_drives(c, rate);
    } catch (const std::exception& e) {
        return e.what();
    }
    return "(opened)";
}
}  // namespace

TEST(CanBudget, TwoOdriveAxesAt1kHzOn1Mbit) {
    // worked example 460 bits/cycle + the 0.5 default heartbeat (10 Hz): 2 × 135 × 10 = 2,700 bit/s
    const BusBudget b = can_bus_budget(odrive_pair(1'000'000, 10.0), 1000.0);
    EXPECT_DOUBLE_EQ(b.tx_bits_per_s, 190'000.0);
    EXPECT_DOUBLE_EQ(b.rx_bits_per_s, 272'700.0);
    EXPECT_DOUBLE_EQ(b.bits_per_s, 462'700.0);
    EXPECT_NEAR(b.share, 0.4627, 1e-12);
    EXPECT_TRUE(b.fits());
    EXPECT_NO_THROW(check_bus_budget(odrive_pair(1'000'000, 10.0), 1000.0));
}

TEST(CanBudget, SameTrafficAt500kbitIsRefusedWithTheNumbers) {
    try {
        check_bus_budget(odrive_pair(500'000, 10.0), 1000.0);
        FAIL() << "accepted 92.5 % of the bus";
    } catch (const CanBackendError& e) {
        EXPECT_EQ(std::string(e.what()),
                  "ddmrnocan0: bus load 462700 bit/s at 1000 Hz is 92.5 % of 500000 bit/s, above the allowed 70 % "
                  "(can.max_bus_load); lower the loop rate or the drives' cyclic rates, or raise the bitrate");
    }
}

TEST(CanBudget, At500kbitAHalfRateLoopWithSlowerEncodersFits) {
    CanBackendConfig c = odrive_pair(500'000, 10.0);
    od(c).odrive.encoder_rate_hz = 500.0;
    od(c).feedback_timeout_s = 0.02;
    // 2 × 95 × 500 + 2 × 135 × (500 + 10) = 95,000 + 137,700 = 232,700 → 46.5 %
    const BusBudget b = can_bus_budget(c, 500.0);
    EXPECT_DOUBLE_EQ(b.bits_per_s, 232'700.0);
    EXPECT_NO_THROW(check_bus_budget(c, 500.0));
}

TEST(CanBudget, AHigherAllowedShareAcceptsWhatTheDefaultRefuses) {
    CanBackendConfig c = odrive_pair(500'000, 10.0);
    c.max_bus_load = 0.95;
    EXPECT_NO_THROW(check_bus_budget(c, 1000.0));
}

TEST(CanBudget, InvalidLoopRateOrShare) {
    EXPECT_THROW(can_bus_budget(odrive_pair(1'000'000, 10.0), 0.0), CanBackendError);
    CanBackendConfig c = odrive_pair(1'000'000, 10.0);
    c.max_bus_load = 0.0;
    EXPECT_THROW(check_bus_budget(c, 1000.0), CanBackendError);
}

TEST(CanFactory, RefusesAnOverBudgetConfigurationBeforeAnyIo) {
    const std::string m = what_of(odrive_pair(500'000, 10.0), 1000.0);
    EXPECT_NE(m.find("bus load 462700 bit/s"), std::string::npos) << m;
}

TEST(CanFactory, VirtualLinkThatIsNotThereFailsNamingTheInterface) {
    const std::string m = what_of(odrive_pair(1'000'000, 10.0), 1000.0);
    EXPECT_NE(m.find("ddmrnocan0: "), std::string::npos) << m;
    EXPECT_TRUE(m.find("AF_CAN not supported by this kernel") != std::string::npos ||
                m.find("no such CAN interface") != std::string::npos)
        << m;
}

TEST(CanFactory, RealLinkThatIsNotThereFailsNamingTheInterface) {
    CanBackendConfig c = odrive_pair(1'000'000, 10.0);
    c.is_virtual = false;
    EXPECT_EQ(what_of(c, 1000.0), "ddmrnocan0: no such CAN interface");
}

TEST(CanFactory, InvalidOdriveWiringIsRefused) {
    CanBackendConfig c = odrive_pair(1'000'000, 10.0);
    od(c).wheel[1].node_id = 0;
    EXPECT_NE(what_of(c, 1000.0).find("same node id"), std::string::npos);
    od(c).wheel[1].node_id = 70;
    EXPECT_NE(what_of(c, 1000.0).find("node id 70 out of range 0..63"), std::string::npos);
}

TEST(CanFactory, OdriveMappingCarriesWiringRatesAndTimeouts) {
    CanBackendConfig c = odrive_pair(1'000'000, 100.0);
    od(c).wheel[0].gear_ratio = 12.5;
    od(c).wheel[1].torque_constant_nm_per_a = 0.08;
    od(c).start_timeout_s = 1.5;
    od(c).feedback_timeout_s = 0.015;
    od(c).odrive.heartbeat_timeout_s = 0.05;
    od(c).odrive.firmware = ddmr::odrive::Firmware::v0_6;
    const ddmr::odrive::OdriveConfig o = ddmr::odrive::to_odrive_config(c);
    EXPECT_EQ(o.axis[0].node_id, 0);
    EXPECT_EQ(o.axis[1].node_id, 1);
    EXPECT_EQ(o.axis[1].direction, -1);
    EXPECT_DOUBLE_EQ(o.axis[0].gear_ratio, 12.5);
    EXPECT_DOUBLE_EQ(o.axis[1].torque_constant_nm_per_a, 0.08);
    EXPECT_EQ(o.start_timeout_ns, 1'500'000'000);
    EXPECT_EQ(o.feedback_timeout_ns, 15'000'000);
    EXPECT_EQ(o.heartbeat_timeout_ns, 50'000'000);
    EXPECT_EQ(o.firmware, ddmr::odrive::Firmware::v0_6);
}

TEST(CanFactory, Cia402BudgetIsTheProtocols) {
    CanBackendConfig c = ddmr::cia402::cia402_can_config();
    c.interface = "ddmrnocan0";
    c.is_virtual = true;
    const BusBudget b = can_bus_budget(c, 1000.0);
    EXPECT_DOUBLE_EQ(b.bits_per_s,
                     ddmr::cia402::cia402_bus_load_bits_per_s(settings_of<ddmr::cia402::Cia402Config>(c), 1000.0));
    EXPECT_GT(b.bits_per_s, 0.0);
    // The CiA 402 defaults (CST, TPDO2 with statusword + torque actual, SYNC) need 70.6 % of
    // 1 Mbit/s at 1 kHz: refused at the default 70 % ...
    EXPECT_NE(what_of(c, 1000.0).find("above the allowed 70 %"), std::string::npos);
    // ... and with a higher allowed share the factory goes as far as the link, not there here.
    c.max_bus_load = 0.8;
    const std::string m = what_of(c, 1000.0);
    EXPECT_NE(m.find("ddmrnocan0: "), std::string::npos) << m;
    EXPECT_TRUE(m.find("AF_CAN not supported by this kernel") != std::string::npos ||
                m.find("no such CAN interface") != std::string::npos)
        << m;
}

TEST(CanFactory, SettingsOfAnotherProtocolAndUnknownProtocolsAreRefused) {
    CanBackendConfig c = odrive_pair(1'000'000, 10.0);
    c.protocol = "cia402";  // odrive settings under the cia402 name
    EXPECT_EQ(what_of(c, 1000.0), "ddmrnocan0: the can: settings are not those of protocol cia402");
    c.protocol = "canopen";
    EXPECT_EQ(what_of(c, 1000.0), "ddmrnocan0: unknown protocol 'canopen' (known: odrive, cia402)");
}
