// ODrive CAN Simple codecs against frames written out by hand from docs/can-protocols.md §1
// (id = node << 5 | cmd; little-endian; IEEE-754 single floats).
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "ddmr/odrive/protocol.hpp"
#include "frames.hpp"

using namespace ddmr::odrive;
using ddmr::test::raw;
using ddmr::test::rtr;
using ddmr::test::same_frame;

// ---- identifiers ----
TEST(OdriveId, NodeShiftedByFiveOrCommand) {
    EXPECT_EQ(make_id(1, static_cast<Cmd>(0x0C)), 0x02Cu);  // the example in docs/can-protocols.md
    EXPECT_EQ(make_id(0, Cmd::heartbeat), 0x001u);
    EXPECT_EQ(make_id(63, Cmd::get_torques), 0x7FCu);
    EXPECT_EQ(node_of(0x02E), 1);
    EXPECT_EQ(cmd_of(0x02E), 0x0E);
}

// ---- host → drive encoders ----
TEST(OdriveEncode, SetInputTorqueNode1OneAndAHalfNm) {
    EXPECT_TRUE(same_frame(encode_set_input_torque(1, 1.5f), raw(0x02E, {0x00, 0x00, 0xC0, 0x3F})));
}
TEST(OdriveEncode, EstopHasNoPayload) { EXPECT_TRUE(same_frame(encode_estop(0), raw(0x002, {}))); }
TEST(OdriveEncode, SetAxisStateClosedLoop) {
    EXPECT_TRUE(
        same_frame(encode_set_axis_state(1, AxisState::closed_loop_control), raw(0x027, {0x08, 0x00, 0x00, 0x00})));
    EXPECT_TRUE(same_frame(encode_set_axis_state(0, AxisState::idle), raw(0x007, {0x01, 0x00, 0x00, 0x00})));
}
TEST(OdriveEncode, SetControllerModeTorquePassthrough) {
    EXPECT_TRUE(same_frame(encode_set_controller_mode(0, ControlMode::torque, InputMode::passthrough),
                           raw(0x00B, {0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00})));
}
TEST(OdriveEncode, SetInputVelWithTorqueFeedForward) {
    EXPECT_TRUE(
        same_frame(encode_set_input_vel(2, 2.0f, -1.0f), raw(0x04D, {0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x80, 0xBF})));
}
TEST(OdriveEncode, SetLimits) {
    EXPECT_TRUE(
        same_frame(encode_set_limits(3, 10.0f, 20.0f), raw(0x06F, {0x00, 0x00, 0x20, 0x41, 0x00, 0x00, 0xA0, 0x41})));
}
TEST(OdriveEncode, ClearErrorsByFirmware) {
    EXPECT_TRUE(same_frame(encode_clear_errors(1, Firmware::v0_5), raw(0x038, {})));
    EXPECT_TRUE(same_frame(encode_clear_errors(1, Firmware::v0_6), raw(0x038, {0x00})));
    EXPECT_TRUE(same_frame(encode_clear_errors(1, Firmware::v0_6, true), raw(0x038, {0x01})));
}
TEST(OdriveEncode, RequestIsARemoteFrameWithTheAnswerLength) {
    EXPECT_TRUE(same_frame(encode_request(1, Cmd::get_encoder_estimates), rtr(0x029, 8)));
    EXPECT_TRUE(same_frame(encode_request(0, Cmd::get_error), rtr(0x003, 8)));
}

// ---- drive → host encoders (used by the simulated drives) ----
TEST(OdriveEncode, Heartbeat05Flags) {
    Heartbeat hb;
    hb.axis_error = 0x00000800;  // watchdog expired (0.5)
    hb.axis_state = 1;
    hb.controller_error_flag = true;
    hb.trajectory_done = true;
    EXPECT_TRUE(same_frame(encode_heartbeat(1, hb, Firmware::v0_5),
                           raw(0x021, {0x00, 0x08, 0x00, 0x00, 0x01, 0x00, 0x00, 0x81})));
    hb = {};
    hb.axis_state = 8;
    hb.motor_error_flag = true;
    hb.encoder_error_flag = true;
    EXPECT_TRUE(same_frame(encode_heartbeat(0, hb, Firmware::v0_5),
                           raw(0x001, {0x00, 0x00, 0x00, 0x00, 0x08, 0x01, 0x01, 0x00})));
}
TEST(OdriveEncode, Heartbeat06ProcedureResultAndTrajectoryDone) {
    Heartbeat hb;
    hb.axis_error = 0x01000000;
    hb.axis_state = 8;
    hb.procedure_result = 2;
    hb.trajectory_done = true;
    EXPECT_TRUE(same_frame(encode_heartbeat(2, hb, Firmware::v0_6),
                           raw(0x041, {0x00, 0x00, 0x00, 0x01, 0x08, 0x02, 0x01, 0x00})));
}
TEST(OdriveEncode, EncoderEstimates) {
    EXPECT_TRUE(same_frame(encode_encoder_estimates(0, 1.0f, -2.5f),
                           raw(0x009, {0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x20, 0xC0})));
}
TEST(OdriveEncode, GetError) {
    EXPECT_TRUE(same_frame(encode_get_error(1, {0x12345678, 0x00000040}),
                           raw(0x023, {0x78, 0x56, 0x34, 0x12, 0x40, 0x00, 0x00, 0x00})));
}
TEST(OdriveEncode, IqTorquesBusVoltageCurrent) {
    EXPECT_TRUE(same_frame(encode_iq(0, 3.0f, 2.5f), raw(0x014, {0x00, 0x00, 0x40, 0x40, 0x00, 0x00, 0x20, 0x40})));
    EXPECT_TRUE(
        same_frame(encode_torques(1, 0.5f, 0.25f), raw(0x03C, {0x00, 0x00, 0x00, 0x3F, 0x00, 0x00, 0x80, 0x3E})));
    EXPECT_TRUE(same_frame(encode_bus_voltage_current(0, 24.0f, 1.5f),
                           raw(0x017, {0x00, 0x00, 0xC0, 0x41, 0x00, 0x00, 0xC0, 0x3F})));
}

// ---- drive → host decoders (used by the driver) ----
TEST(OdriveDecode, Heartbeat05) {
    const auto d = decode_heartbeat(raw(0x021, {0x40, 0x00, 0x00, 0x00, 0x01, 0x01, 0x00, 0x80}), Firmware::v0_5);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.node, 1);
    EXPECT_EQ(d.value.axis_error, 0x40u);
    EXPECT_EQ(d.value.axis_state, 1);
    EXPECT_TRUE(d.value.motor_error_flag);
    EXPECT_FALSE(d.value.encoder_error_flag);
    EXPECT_FALSE(d.value.controller_error_flag);
    EXPECT_TRUE(d.value.trajectory_done);
}
TEST(OdriveDecode, Heartbeat06) {
    const auto d = decode_heartbeat(raw(0x001, {0x00, 0x00, 0x00, 0x00, 0x08, 0x03, 0x01, 0x00}), Firmware::v0_6);
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.axis_state, 8);
    EXPECT_EQ(d.value.procedure_result, 3);
    EXPECT_TRUE(d.value.trajectory_done);
}
TEST(OdriveDecode, HeartbeatWithUnknownAxisStateIsRefused) {
    for (std::uint8_t s : {std::uint8_t{5}, std::uint8_t{12}, std::uint8_t{0xFF}}) {
        const auto d = decode_heartbeat(raw(0x001, {0, 0, 0, 0, s, 0, 0, 0}), Firmware::v0_5);
        EXPECT_EQ(d.error, DecodeError::bad_value) << int(s);
        EXPECT_EQ(d.value.axis_state, 0);
        EXPECT_EQ(d.value.axis_error, 0u);
    }
}
TEST(OdriveDecode, HeartbeatWithWrongDlcIsRefused) {
    EXPECT_EQ(decode_heartbeat(raw(0x001, {0, 0, 0, 0, 8}), Firmware::v0_5).error, DecodeError::wrong_dlc);
}
TEST(OdriveDecode, EncoderEstimates) {
    const auto d = decode_encoder_estimates(raw(0x029, {0x00, 0x00, 0x80, 0x3F, 0x00, 0x00, 0x20, 0xC0}));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.node, 1);
    EXPECT_EQ(d.value.pos_turns, 1.0f);
    EXPECT_EQ(d.value.vel_turns_s, -2.5f);
}
TEST(OdriveDecode, EncoderEstimatesNaNOrInfAreRefused) {
    auto d = decode_encoder_estimates(raw(0x009, {0x00, 0x00, 0xC0, 0x7F, 0x00, 0x00, 0x00, 0x00}));  // NaN position
    EXPECT_EQ(d.error, DecodeError::not_finite);
    EXPECT_EQ(d.value.pos_turns, 0.0f);
    d = decode_encoder_estimates(raw(0x009, {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0xFF}));  // -Inf velocity
    EXPECT_EQ(d.error, DecodeError::not_finite);
}
TEST(OdriveDecode, EncoderEstimatesWrongDlcWrongCmdExtendedRemote) {
    EXPECT_EQ(decode_encoder_estimates(raw(0x009, {0x00, 0x00, 0x80, 0x3F})).error, DecodeError::wrong_dlc);
    EXPECT_EQ(decode_encoder_estimates(raw(0x00A, {0, 0, 0, 0, 0, 0, 0, 0})).error, DecodeError::wrong_cmd);
    auto ext = raw(0x009, {0, 0, 0, 0, 0, 0, 0, 0});
    ext.extended = true;
    EXPECT_EQ(decode_encoder_estimates(ext).error, DecodeError::not_standard_data);
    EXPECT_EQ(decode_encoder_estimates(rtr(0x009, 8)).error, DecodeError::not_standard_data);
}
TEST(OdriveDecode, GetError) {
    const auto d = decode_get_error(raw(0x003, {0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80}));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.active_errors, 1u);
    EXPECT_EQ(d.value.disarm_reason, 0x80000000u);
    EXPECT_EQ(decode_get_error(raw(0x003, {1, 0, 0, 0})).error, DecodeError::wrong_dlc);
}
TEST(OdriveDecode, IqTorquesBusVoltageCurrent) {
    const auto iq = decode_iq(raw(0x034, {0x00, 0x00, 0x40, 0x40, 0x00, 0x00, 0x20, 0x40}));
    ASSERT_TRUE(iq.ok());
    EXPECT_EQ(iq.value.setpoint_a, 3.0f);
    EXPECT_EQ(iq.value.measured_a, 2.5f);
    const auto t = decode_torques(raw(0x01C, {0x00, 0x00, 0x00, 0x3F, 0x00, 0x00, 0x80, 0xBE}));
    ASSERT_TRUE(t.ok());
    EXPECT_EQ(t.value.target_nm, 0.5f);
    EXPECT_EQ(t.value.estimate_nm, -0.25f);
    const auto v = decode_bus_voltage_current(raw(0x017, {0x00, 0x00, 0xC0, 0x41, 0x00, 0x00, 0xC0, 0x3F}));
    ASSERT_TRUE(v.ok());
    EXPECT_EQ(v.value.voltage_v, 24.0f);
    EXPECT_EQ(v.value.current_a, 1.5f);
    EXPECT_EQ(decode_torques(raw(0x01C, {0, 0, 0xC0, 0x7F, 0, 0, 0, 0})).error, DecodeError::not_finite);
    EXPECT_EQ(decode_iq(raw(0x014, {0, 0, 0, 0, 0, 0, 0x80, 0x7F})).error, DecodeError::not_finite);
    EXPECT_EQ(decode_bus_voltage_current(raw(0x017, {0, 0, 0, 0})).error, DecodeError::wrong_dlc);
}

// ---- host → drive decoders (used by the simulated drives) ----
TEST(OdriveDecode, SetInputTorque) {
    const auto d = decode_set_input_torque(raw(0x02E, {0x00, 0x00, 0xC0, 0x3F}));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.node, 1);
    EXPECT_EQ(d.value, 1.5f);
    EXPECT_EQ(decode_set_input_torque(raw(0x02E, {0x00, 0x00, 0xC0, 0x7F})).error, DecodeError::not_finite);
    EXPECT_EQ(decode_set_input_torque(raw(0x02E, {0x00, 0x00, 0xC0, 0x3F, 0, 0, 0, 0})).error, DecodeError::wrong_dlc);
}
TEST(OdriveDecode, SetAxisState) {
    const auto d = decode_set_axis_state(raw(0x027, {0x08, 0x00, 0x00, 0x00}));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value, AxisState::closed_loop_control);
    EXPECT_EQ(decode_set_axis_state(raw(0x027, {0x05, 0x00, 0x00, 0x00})).error, DecodeError::bad_value);
    EXPECT_EQ(decode_set_axis_state(raw(0x027, {0x08, 0x00, 0x00, 0x01})).error, DecodeError::bad_value);
}
TEST(OdriveDecode, SetControllerMode) {
    const auto d = decode_set_controller_mode(raw(0x00B, {0x01, 0, 0, 0, 0x01, 0, 0, 0}));
    ASSERT_TRUE(d.ok());
    EXPECT_EQ(d.value.control_mode, ControlMode::torque);
    EXPECT_EQ(d.value.input_mode, InputMode::passthrough);
    EXPECT_EQ(decode_set_controller_mode(raw(0x00B, {0x04, 0, 0, 0, 0x01, 0, 0, 0})).error, DecodeError::bad_value);
    EXPECT_EQ(decode_set_controller_mode(raw(0x00B, {0x01, 0, 0, 0, 0x04, 0, 0, 0})).error, DecodeError::bad_value);
}
TEST(OdriveDecode, SetInputVelAndSetLimits) {
    const auto v = decode_set_input_vel(raw(0x04D, {0x00, 0x00, 0x00, 0x40, 0x00, 0x00, 0x80, 0xBF}));
    ASSERT_TRUE(v.ok());
    EXPECT_EQ(v.value.vel_turns_s, 2.0f);
    EXPECT_EQ(v.value.torque_ff_nm, -1.0f);
    const auto l = decode_set_limits(raw(0x06F, {0x00, 0x00, 0x20, 0x41, 0x00, 0x00, 0xA0, 0x41}));
    ASSERT_TRUE(l.ok());
    EXPECT_EQ(l.value.vel_limit_turns_s, 10.0f);
    EXPECT_EQ(l.value.current_limit_a, 20.0f);
    EXPECT_EQ(decode_set_limits(raw(0x06F, {0, 0, 0x80, 0x7F, 0, 0, 0, 0})).error, DecodeError::not_finite);
}
TEST(OdriveDecode, EstopAndClearErrors) {
    EXPECT_TRUE(decode_estop(raw(0x022, {})).ok());
    EXPECT_EQ(decode_estop(raw(0x022, {0x00})).error, DecodeError::wrong_dlc);
    EXPECT_TRUE(decode_clear_errors(raw(0x038, {})).ok());
    const auto c = decode_clear_errors(raw(0x038, {0x01}));
    ASSERT_TRUE(c.ok());
    EXPECT_TRUE(c.value.identify);
    EXPECT_EQ(decode_clear_errors(raw(0x038, {0x02})).error, DecodeError::bad_value);
    EXPECT_EQ(decode_clear_errors(raw(0x038, {0, 0})).error, DecodeError::wrong_dlc);
}
TEST(OdriveDecode, RemoteRequest) {
    const auto r = decode_request(rtr(0x029, 8));
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.node, 1);
    EXPECT_EQ(r.value, Cmd::get_encoder_estimates);
    EXPECT_EQ(decode_request(rtr(0x02E, 4)).error, DecodeError::wrong_cmd);  // a command, not a Get_*
    EXPECT_EQ(decode_request(raw(0x029, {})).error, DecodeError::not_standard_data);
}

TEST(OdriveNames, AxisStatesAndErrors) {
    EXPECT_STREQ(axis_state_name(8), "closed_loop_control");
    EXPECT_STREQ(axis_state_name(1), "idle");
    EXPECT_STREQ(axis_state_name(5), "unknown");
    EXPECT_TRUE(is_known_axis_state(11));
    EXPECT_FALSE(is_known_axis_state(5));
}
