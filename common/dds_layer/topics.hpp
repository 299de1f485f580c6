#pragma once
// Topic names and the QoS profile of each, in one place (README, "QoS").

#include "dds_layer/qos.hpp"

namespace mao::dds_layer {

inline constexpr const char* kTopicEpl = "mao_epl";                      // EplMeasurement, sensor stream
inline constexpr const char* kTopicElevation = "mao_elevation";          // Elevation, sensor stream
inline constexpr const char* kTopicHomology = "mao_homology";            // HomologyCorrection, sensor stream
inline constexpr const char* kTopicDisturbance = "mao_disturbance";      // Disturbance, sensor stream
inline constexpr const char* kTopicCommand = "mao_command";              // SubreflectorCommand, command
inline constexpr const char* kTopicState = "mao_state";                  // SubreflectorState, sensor stream
inline constexpr const char* kTopicTelemetry = "mao_telemetry";          // ControllerTelemetry, sensor stream
inline constexpr const char* kTopicWeather = "mao_weather";              // Weather, sensor stream
inline constexpr const char* kTopicStatus = "mao_status";                // ComponentStatus, latched state
inline constexpr const char* kTopicOperatorCommand = "mao_operator_command";  // OperatorCommand
inline constexpr const char* kTopicOperatorAck = "mao_operator_ack";          // OperatorAck
inline constexpr const char* kTopicFault = "mao_fault";                  // Fault, latched state

}  // namespace mao::dds_layer
