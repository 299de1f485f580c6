#pragma once
// Each service's program as a function: parses its options from argv (argv[0]
// its program name), builds the service and runs it until it is stopped
// (SIGINT / SIGTERM, service::stop_all_services, or its own end); returns
// its exit code (service_shell.hpp). mao-<name>'s main calls one; the
// composition host mao-services runs several in one process, one thread
// each (README, "How a service is built").

namespace mao::services {

int run_actuator(int argc, char** argv);
int run_controller(int argc, char** argv);
int run_homology(int argc, char** argv);
int run_scenario_player(int argc, char** argv);
int run_sensor_bridge(int argc, char** argv);

}  // namespace mao::services
