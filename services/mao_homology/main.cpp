// mao-homology: the homology model g(gamma) as a DDS service.
#include <CLI/CLI.hpp>
#include <iostream>

#include <boost/asio/io_context.hpp>

#include "services/service_mains.hpp"
#include "cli/parse.hpp"
#include "config/loader.hpp"
#include "services/mao_homology/homology_service.hpp"

int mao::services::run_homology(int argc, char** argv) {
  CLI::App app{"mao-homology: homology model service (elevation in, g(gamma) out)"};
  mao::service::ShellOptions shell_options;
  shell_options.service = "homology";
  mao::service::ProfileOptions profile_options;
  mao::service::add_profile_options(app, profile_options);
  mao::service::add_shell_options(app, shell_options);
  if (const auto code = mao::cli::parse_or_exit(app, argc, argv, "mao-homology", std::cout, std::cerr)) return *code;
  return mao::service::run_service_main("mao-homology", [&] {
    const auto profile = mao::service::load_service_profile(profile_options);
    boost::asio::io_context io;
    mao::service::ServiceShell shell(io, shell_options);
    mao::services::HomologyService service(shell, profile);
    return shell.run();
  });
}

#ifndef MAO_COMPOSITION_HOST  // mao-services runs run_homology beside others
int main(int argc, char** argv) { return mao::services::run_homology(argc, argv); }
#endif
