// mao-record's column lists against idl/mao.idl (the drift guard), and its
// files byte for byte against what mao-record wrote before its CSV writer
// became common/report's (the golden lines below were produced by main's
// record_core.cpp at 3dfc2db from the samples built here; the columns added
// since, writer_incarnation of five topics, are marked).
//
// The guard parses the IDL itself (comments, annotations, arrays),
// independently of record_fields_gen, which writes record_core.cpp's fields()
// from it: a field the generated columns miss fails
// RecordFields.EveryIdlFieldIsAColumnInIdlOrder; a new struct that is neither
// recorded nor listed in kNotRecorded fails it too. Two tests feed the guard
// an IDL with one field or struct more and check that it names it.

#include <gtest/gtest.h>

#include <algorithm>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "campaign_record.hpp"
#include "record_core.hpp"

namespace {

using mao::record::CsvColumns;
using mao::record::recorded_fields;
namespace fs = std::filesystem;

std::string read_file(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Struct name -> field names in order, from IDL text: comments removed,
// annotations (@key, @unit("m"), @final) dropped, "type name[N];" -> name.
std::map<std::string, std::vector<std::string>> idl_structs(std::string text) {
  text = std::regex_replace(text, std::regex(R"(//[^\n]*)"), "");
  text = std::regex_replace(text, std::regex(R"(/\*[\s\S]*?\*/)"), "");
  text = std::regex_replace(text, std::regex(R"(@\w+(\([^)]*\))?)"), "");
  std::map<std::string, std::vector<std::string>> out;
  const std::regex structure(R"(\bstruct\s+(\w+)\s*\{([^}]*)\})");
  const std::regex member(R"(([\w:<>\s]+?)\s+(\w+)\s*(\[[^\]]*\])?\s*$)");
  for (std::sregex_iterator it(text.begin(), text.end(), structure), end; it != end; ++it) {
    std::vector<std::string>& fields = out[(*it)[1]];
    std::stringstream body((*it)[2].str());
    for (std::string declaration; std::getline(body, declaration, ';');) {
      if (declaration.find_first_not_of(" \t\r\n") == std::string::npos) continue;
      std::smatch m;
      if (!std::regex_search(declaration, m, member)) {
        ADD_FAILURE() << "struct " << (*it)[1] << ": cannot read member '" << declaration << "'";
        continue;
      }
      fields.push_back(m[2]);
    }
  }
  return out;
}

// The columns mao-record should have for an IDL struct: its fields in IDL
// order, writer_incarnation last, OperatorCommand.values and OperatorAck.values as "value".
std::vector<std::string> expected_columns(const std::string& name, std::vector<std::string> fields) {
  const auto wi = std::find(fields.begin(), fields.end(), "writer_incarnation");
  if (wi != fields.end()) {
    fields.erase(wi);
    fields.emplace_back("writer_incarnation");
  }
  if (name == "OperatorCommand" || name == "OperatorAck") std::replace(fields.begin(), fields.end(), std::string("values"), std::string("value"));
  return fields;
}

// Every recorded type, by its IDL struct name.
const std::map<std::string, std::function<std::vector<std::string>()>>& recorded() {
  static const std::map<std::string, std::function<std::vector<std::string>()>> table = {
      {"EplMeasurement", recorded_fields<mao_msg_EplMeasurement>},
      {"Elevation", recorded_fields<mao_msg_Elevation>},
      {"HomologyCorrection", recorded_fields<mao_msg_HomologyCorrection>},
      {"Disturbance", recorded_fields<mao_msg_Disturbance>},
      {"SubreflectorCommand", recorded_fields<mao_msg_SubreflectorCommand>},
      {"SubreflectorState", recorded_fields<mao_msg_SubreflectorState>},
      {"Weather", recorded_fields<mao_msg_Weather>},
      {"ControllerTelemetry", recorded_fields<mao_msg_ControllerTelemetry>},
      {"ComponentStatus", recorded_fields<mao_msg_ComponentStatus>},
      {"OperatorCommand", recorded_fields<mao_msg_OperatorCommand>},
      {"OperatorAck", recorded_fields<mao_msg_OperatorAck>},
      {"Fault", recorded_fields<mao_msg_Fault>},
  };
  return table;
}

// IDL structs mao-record does not write, and why (none today: mao_fault is
// recorded too, and mao-campaign's record/mao_fault.csv is that file).
const std::map<std::string, std::string> kNotRecorded = {};

// What is wrong between the IDL text and mao-record's columns; empty when nothing.
std::vector<std::string> drift(const std::string& idl_text) {
  std::vector<std::string> problems;
  const auto idl = idl_structs(idl_text);
  for (const auto& [name, fields] : idl) {
    const auto r = recorded().find(name);
    if (r == recorded().end()) {
      if (kNotRecorded.count(name) == 0) problems.push_back("struct " + name + " is neither recorded nor in kNotRecorded");
      continue;
    }
    const auto expected = expected_columns(name, fields);
    const auto actual = r->second();
    for (const auto& f : expected) {
      if (std::find(actual.begin(), actual.end(), f) == actual.end()) {
        problems.push_back(name + ": IDL field " + f + " is not recorded");
      }
    }
    for (const auto& f : actual) {
      if (std::find(expected.begin(), expected.end(), f) == expected.end()) {
        problems.push_back(name + ": recorded field " + f + " is not in the IDL");
      }
    }
    if (problems.empty() && actual != expected) problems.push_back(name + ": columns not in IDL order");
  }
  for (const auto& [name, columns] : recorded()) {
    if (idl.count(name) == 0) problems.push_back("recorded struct " + name + " is not in the IDL");
  }
  return problems;
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += x + "\n";
  return s;
}

const fs::path kIdl = fs::path(MAO_SOURCE_DIR) / "idl" / "mao.idl";

TEST(RecordFields, TheIdlParserReadsEveryStructOfMaoIdl) {
  const auto idl = idl_structs(read_file(kIdl));
  EXPECT_EQ(idl.size(), recorded().size() + kNotRecorded.size());
  // Spot checks against the IDL as written (arrays, @key, @unit, a typedef'd name).
  const std::vector<std::string> ack = {"telescope_id", "service", "command_id", "issuer", "result", "reason",
                                        "kind",         "value_count", "values"};
  EXPECT_EQ(idl.at("OperatorAck"), ack);
  const std::vector<std::string> epl = {"telescope_id",   "sequence_number", "writer_incarnation", "source_time_ns",
                                        "integration_s",  "radiator_count",  "epl_m",              "valid",
                                        "quality",        "source"};
  EXPECT_EQ(idl.at("EplMeasurement"), epl);
}

TEST(RecordFields, EveryIdlFieldIsAColumnInIdlOrder) {
  const auto problems = drift(read_file(kIdl));
  EXPECT_TRUE(problems.empty()) << join(problems);
}

TEST(RecordFields, TheGuardNamesAFieldAddedToTheIdl) {
  std::string idl = read_file(kIdl);
  const std::string anchor = "@unit(\"s\") double integration_s;";
  const auto at = idl.find(anchor);
  ASSERT_NE(at, std::string::npos);
  idl.insert(at + anchor.size(), "\n  @unit(\"m\") double extra_m;  // a field added, not recorded");
  const auto problems = drift(idl);
  ASSERT_EQ(problems.size(), 1u) << join(problems);
  EXPECT_EQ(problems[0], "EplMeasurement: IDL field extra_m is not recorded");
}

TEST(RecordFields, TheGuardNamesAStructAddedToTheIdl) {
  std::string idl = read_file(kIdl);
  const auto at = idl.rfind("};  // module msg");
  ASSERT_NE(at, std::string::npos);
  idl.insert(at, "@final struct Extra {\n  unsigned long long sequence_number;\n};\n");
  const auto problems = drift(idl);
  ASSERT_EQ(problems.size(), 1u) << join(problems);
  EXPECT_EQ(problems[0], "struct Extra is neither recorded nor in kNotRecorded");
}

// Samples with every field set to a value of its own (m = 2 radiators, n = 2 axes).
template <std::size_t N>
void put_name(char (&field)[N], const char* text) {
  std::memset(field, 0, N);
  std::strncpy(field, text, N - 1);
}

mao_msg_EplMeasurement epl_sample() {
  mao_msg_EplMeasurement s{};
  put_name(s.telescope_id, "nobeyama45m");
  s.sequence_number = 11; s.writer_incarnation = 12; s.source_time_ns = 13; s.integration_s = 0.25;
  s.radiator_count = 2; s.epl_m[0] = 1e-3; s.epl_m[1] = -2.5e-4; s.valid[0] = true; s.quality[1] = 0.125;
  put_name(s.source, "corr, \"fit\"");
  return s;
}
mao_msg_Elevation elevation_sample() {
  mao_msg_Elevation s{};
  put_name(s.telescope_id, "nobeyama45m");
  s.sequence_number = 21; s.writer_incarnation = 22; s.source_time_ns = -23; s.elevation_deg = 45.5;
  return s;
}
mao_msg_Weather weather_sample() {
  mao_msg_Weather s{};
  put_name(s.telescope_id, "nobeyama45m");
  s.sequence_number = 31; s.writer_incarnation = 32; s.source_time_ns = 33; s.wind_m_per_s = 3.5;
  s.temperature_c = -1.25; s.elevation_deg = 60; put_name(s.source, "cosmos");
  return s;
}
mao_msg_HomologyCorrection homology_sample() {
  mao_msg_HomologyCorrection s{};
  put_name(s.telescope_id, "nobeyama45m");
  s.sequence_number = 41; s.writer_incarnation = 42; s.source_time_ns = 43; s.elevation_sequence = 44;
  s.elevation_deg = 30.0; put_name(s.model_id, "sine-2024"); s.radiator_count = 2; s.g_m[0] = 0.1; s.g_m[1] = 0.2;
  s.in_range = true;
  return s;
}
mao_msg_Disturbance disturbance_sample() {
  mao_msg_Disturbance s{};
  put_name(s.telescope_id, "nobeyama45m");
  s.sequence_number = 51; s.writer_incarnation = 52; s.source_time_ns = 53; s.scenario_time_s = 1.5;
  s.radiator_count = 2; s.w_m[0] = 0.3; s.w_m[1] = -0.0;
  return s;
}
mao_msg_SubreflectorCommand command_sample() {
  mao_msg_SubreflectorCommand s{};
  put_name(s.telescope_id, "nobeyama45m");
  s.sequence_number = 61; s.writer_incarnation = 62; s.source_time_ns = 63; s.epl_sequence = 64;
  s.axis_count = 2; s.u_m[0] = 1e-4; s.u_m[1] = 2e-4; s.u_tilde_m[0] = 3e-4; s.u_tilde_m[1] = 4e-4;
  s.saturated[0] = mao_msg_SATURATION_UPPER; s.saturated[1] = mao_msg_SATURATION_LOWER;
  return s;
}
mao_msg_SubreflectorState state_sample() {
  mao_msg_SubreflectorState s{};
  put_name(s.telescope_id, "nobeyama45m");
  s.sequence_number = 71; s.writer_incarnation = 72; s.source_time_ns = 73; s.command_sequence = 74;
  s.epl_sequence = 75; s.command_applied_time_ns = 76; s.axis_count = 2; s.p_m[0] = 0.01; s.p_m[1] = 0.02;
  s.target_m[0] = 0.03; s.target_m[1] = 0.04; s.holding = true;
  return s;
}
mao_msg_ControllerTelemetry telemetry_sample() {
  mao_msg_ControllerTelemetry s{};
  put_name(s.telescope_id, "nobeyama45m");
  s.sequence_number = 81; s.writer_incarnation = 82; s.source_time_ns = 83; s.epl_sequence = 84;
  s.mode = mao_msg_MODE_CLOSED_LOOP; s.interval_s = 0.01; s.radiator_count = 2; s.axis_count = 2;
  for (int i = 0; i < 2; ++i) {
    s.q_hat_m[i] = 1 + i; s.g_m[i] = 3 + i; s.epl_offset_m[i] = 5 + i; s.xi_hat_m[i] = 7 + i;
    s.v_m_times_s[i] = 9 + i; s.u_tilde_m[i] = 11 + i; s.u_m[i] = 13 + i;
  }
  return s;
}
mao_msg_ComponentStatus status_sample() {
  mao_msg_ComponentStatus s{};
  put_name(s.telescope_id, "nobeyama45m"); put_name(s.service, "controller");
  s.sequence_number = 91; s.writer_incarnation = 92; s.source_time_ns = 93; s.state = mao_msg_STATE_ENABLED;
  put_name(s.reason, "enabled by maoctl"); s.input_late = true; s.deadline_misses = 94; s.samples_in = 95;
  s.samples_out = 96; s.rejected = 97; put_name(s.detail, "heartbeat_s=0.5 lost=a@h:1,b@h:2");
  put_name(s.host, "obs1"); s.pid = 98;
  return s;
}
mao_msg_OperatorCommand operator_command_sample() {
  mao_msg_OperatorCommand s{};
  put_name(s.telescope_id, "nobeyama45m"); put_name(s.service, "*"); s.command_id = 101;
  put_name(s.issuer, "maoctl@obs1"); s.kind = mao_msg_CMD_SET_GAINS; s.value_count = 2; s.values[0] = 0.5;
  s.values[1] = 1.5;
  return s;
}
mao_msg_OperatorAck operator_ack_sample() {
  mao_msg_OperatorAck s{};
  put_name(s.telescope_id, "nobeyama45m"); put_name(s.service, "controller"); s.command_id = 111;
  put_name(s.issuer, "maoctl@obs1"); s.result = mao_msg_ACK_REJECTED; put_name(s.reason, "k_i must be > 0");
  s.kind = mao_msg_CMD_SET_GAINS; s.value_count = 2; s.values[0] = -0.5; s.values[1] = 1.5;  // the command answered
  return s;
}

template <class T>
std::pair<std::string, std::string> header_and_row(const T& sample) {
  CsvColumns<T> columns;
  std::pair<std::string, std::string> out;
  out.first = columns.header(sample);
  columns.row(out.second, sample, 1234);
  return out;
}

// main's header / row, and the columns added since (", writer_incarnation"
// at the end: the drift guard found them missing).
void expect_golden(const std::pair<std::string, std::string>& actual, const std::string& header,
                   const std::string& row, const std::string& added_header = "", const std::string& added_row = "") {
  EXPECT_EQ(actual.first, header + added_header);
  EXPECT_EQ(actual.second, row + added_row);
}

TEST(RecordCsv, EveryTopicsHeaderAndRowAreAsBefore) {
  expect_golden(header_and_row(epl_sample()),
                "receive_time_ns,telescope_id,sequence_number,source_time_ns,integration_s,radiator_count,epl_m1,epl_m2,valid1,valid2,quality1,quality2,source",
                "1234,nobeyama45m,11,13,0.25,2,0.001,-0.00025,1,0,0,0.125,\"corr, \"\"fit\"\"\"", ",writer_incarnation", ",12");
  expect_golden(header_and_row(elevation_sample()),
                "receive_time_ns,telescope_id,sequence_number,source_time_ns,elevation_deg",
                "1234,nobeyama45m,21,-23,45.5", ",writer_incarnation", ",22");
  expect_golden(header_and_row(weather_sample()),
                "receive_time_ns,telescope_id,sequence_number,source_time_ns,wind_m_per_s,temperature_c,elevation_deg,source",
                "1234,nobeyama45m,31,33,3.5,-1.25,60,cosmos", ",writer_incarnation", ",32");
  expect_golden(header_and_row(homology_sample()),
                "receive_time_ns,telescope_id,sequence_number,source_time_ns,elevation_sequence,elevation_deg,model_id,radiator_count,g_m1,g_m2,in_range",
                "1234,nobeyama45m,41,43,44,30,sine-2024,2,0.1,0.2,1", ",writer_incarnation", ",42");
  expect_golden(header_and_row(disturbance_sample()),
                "receive_time_ns,telescope_id,sequence_number,source_time_ns,scenario_time_s,radiator_count,w_m1,w_m2",
                "1234,nobeyama45m,51,53,1.5,2,0.3,0", ",writer_incarnation", ",52");
  expect_golden(header_and_row(command_sample()),
                "receive_time_ns,telescope_id,sequence_number,source_time_ns,epl_sequence,axis_count,u_m1,u_m2,u_tilde_m1,u_tilde_m2,saturated1,saturated2,writer_incarnation",
                "1234,nobeyama45m,61,63,64,2,1e-04,2e-04,3e-04,4e-04,1,2,62");
  expect_golden(header_and_row(state_sample()),
                "receive_time_ns,telescope_id,sequence_number,source_time_ns,command_sequence,epl_sequence,command_applied_time_ns,axis_count,p_m1,p_m2,target_m1,target_m2,holding,writer_incarnation",
                "1234,nobeyama45m,71,73,74,75,76,2,0.01,0.02,0.03,0.04,1,72");
  expect_golden(header_and_row(telemetry_sample()),
                "receive_time_ns,telescope_id,sequence_number,source_time_ns,epl_sequence,mode,interval_s,radiator_count,axis_count,q_hat_m1,q_hat_m2,g_m1,g_m2,epl_offset_m1,epl_offset_m2,xi_hat_m1,xi_hat_m2,v_m_times_s1,v_m_times_s2,u_tilde_m1,u_tilde_m2,u_m1,u_m2,writer_incarnation",
                "1234,nobeyama45m,81,83,84,CLOSED_LOOP,0.01,2,2,1,2,3,4,5,6,7,8,9,10,11,12,13,14,82");
  expect_golden(header_and_row(status_sample()),
                "receive_time_ns,telescope_id,service,sequence_number,source_time_ns,state,reason,input_late,deadline_misses,samples_in,samples_out,rejected,detail,host,pid,writer_incarnation",
                "1234,nobeyama45m,controller,91,93,ENABLED,enabled by maoctl,1,94,95,96,97,\"heartbeat_s=0.5 lost=a@h:1,b@h:2\",obs1,98,92");
  expect_golden(header_and_row(operator_command_sample()),
                "receive_time_ns,telescope_id,service,command_id,issuer,kind,value_count,value1,value2,value3,value4,value5,value6,value7,value8,value9,value10,value11,value12,value13,value14,value15,value16,value17,value18,value19,value20,value21,value22,value23,value24,value25,value26,value27,value28,value29,value30,value31,value32,value33,value34,value35,value36,value37,value38,value39,value40,value41,value42,value43,value44,value45,value46,value47,value48,value49,value50,value51,value52,value53,value54,value55,value56,value57,value58,value59,value60,value61,value62,value63,value64",
                "1234,nobeyama45m,*,101,maoctl@obs1,SET_GAINS,2,0.5,1.5,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0");
  std::string value_columns;
  for (int k = 1; k <= 64; ++k) value_columns += ",value" + std::to_string(k);
  expect_golden(header_and_row(operator_ack_sample()),
                "receive_time_ns,telescope_id,service,command_id,issuer,result,reason",
                "1234,nobeyama45m,controller,111,maoctl@obs1,REJECTED,k_i must be > 0",
                // The command it answers (issue 24 item 7: the acks are the audit trail).
                ",kind,value_count" + value_columns, ",SET_GAINS,2,-0.5,1.5,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0");
}

// mao_fault: every field in IDL order (writer_incarnation last), all 8
// parameter slots, the state by name, an open end as "inf".
mao_msg_Fault fault_sample(mao_msg_FaultState state, std::int64_t source_time_ns, double scenario_time_s) {
  mao_msg_Fault s{};
  put_name(s.telescope_id, "nobeyama45m");
  put_name(s.fault_id, "bias-c");
  s.sequence_number = 121; s.writer_incarnation = 122; s.source_time_ns = source_time_ns;
  s.scenario_time_s = scenario_time_s; s.speed = 1.0;
  put_name(s.kind, "feed-bias"); put_name(s.target, "radiator:c");
  s.start_s = 2.0; s.end_s = std::numeric_limits<double>::infinity();
  s.parameters[0] = 1e-3; s.seed = 7; s.fault_state = state;
  put_name(s.description, "bias, 1 mm");
  return s;
}

TEST(RecordCsv, FaultAnnouncementsHaveEveryFieldAndTheCampaignReadsThem) {
  expect_golden(header_and_row(fault_sample(mao_msg_FAULT_ACTIVE, 133, 2.0)),
                "receive_time_ns,telescope_id,fault_id,sequence_number,source_time_ns,scenario_time_s,speed,kind,target,"
                "start_s,end_s,parameters1,parameters2,parameters3,parameters4,parameters5,parameters6,parameters7,"
                "parameters8,seed,fault_state,description,writer_incarnation",
                "1234,nobeyama45m,bias-c,121,133,2,1,feed-bias,radiator:c,2,inf,0.001,0,0,0,0,0,0,0,7,ACTIVE,"
                "\"bias, 1 mm\",122", "", "");
  // mao-campaign's record/mao_fault.csv is this file: read_record takes the
  // announcements from it (on the scenario clock of the player's disturbance
  // samples: offset 5 s here).
  const fs::path dir = fs::temp_directory_path() / ("mao-record-fault-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    mao::record::TopicCsv<mao_msg_Disturbance> disturbance(dir / "mao_disturbance.csv");
    auto d = disturbance_sample();
    d.source_time_ns = 6'000'000'000;
    d.scenario_time_s = 1.0;
    disturbance.write(d, 6'000'000'000);
    mao::record::TopicCsv<mao_msg_Fault> sut(dir / "mao_fault.csv");
    sut.write(fault_sample(mao_msg_FAULT_PENDING, 5'500'000'000, 0.5), 5'501'000'000);
    sut.write(fault_sample(mao_msg_FAULT_ACTIVE, 7'000'000'000, 2.0), 7'002'000'000);
    sut.close();
    disturbance.close();
  }
  double offset = 0.0;
  const auto record = mao::campaign::read_record(dir, "nobeyama45m", offset);
  EXPECT_DOUBLE_EQ(offset, 5e9);
  ASSERT_EQ(record.announcements.size(), 2u);
  EXPECT_EQ(record.announcements[1].id, "bias-c");
  EXPECT_EQ(record.announcements[1].kind, "feed-bias");
  EXPECT_EQ(record.announcements[1].target, "radiator:c");
  EXPECT_EQ(record.announcements[0].state, "PENDING");
  EXPECT_EQ(record.announcements[1].state, "ACTIVE");
  EXPECT_DOUBLE_EQ(record.announcements[1].t_rx, 2.002);
  EXPECT_DOUBLE_EQ(record.announcements[1].scenario_time_s, 2.0);
  EXPECT_DOUBLE_EQ(record.announcements[1].start_s, 2.0);
  EXPECT_TRUE(std::isinf(record.announcements[1].end_s));
  fs::remove_all(dir);
}

TEST(RecordCsv, RunCsvIsAsBefore) {
  const fs::path dir = fs::temp_directory_path() / ("mao-record-fields-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  {
    mao::record::RunCsv sut(dir / "run.csv");
    mao::record::RunRow row;
    row.t_s = 0.5;
    row.w = {0.1, std::nan("")};
    row.y = {1e-3, -2e-3};
    row.g = {0.0, -0.0};
    row.q = {1.0 / 3.0, 2.5};
    row.xi = {1e-7};
    row.v = {-4.0};
    row.ut = {5.5};
    row.u = {6.0};
    row.p = {std::nan("")};
    sut.write(row);
    row.t_s = 1.0;
    sut.write(row);
    sut.close();
  }
  // main's RunCsv wrote exactly these bytes for these rows.
  EXPECT_EQ(read_file(dir / "run.csv"),
            "t,w1,w2,y1,y2,g1,g2,q1,q2,xi1,v1,ut1,u1,p1\n"
            "0.5,0.1,nan,0.001,-0.002,0,0,0.3333333333333333,2.5,1e-07,-4,5.5,6,nan\n"
            "1,0.1,nan,0.001,-0.002,0,0,0.3333333333333333,2.5,1e-07,-4,5.5,6,nan\n");
  fs::remove_all(dir);
}

}  // namespace
