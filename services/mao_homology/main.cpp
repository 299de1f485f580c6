// mao-homology: the homology model g(gamma) as a DDS service.
#include "services/service_mains.hpp"
#include "service/service_main.hpp"
#include "services/mao_homology/homology_service.hpp"

int mao::services::run_homology(int argc, char** argv) {
  mao::service::ServiceProgram program("homology",
                                      "mao-homology: homology model service (elevation in, g(gamma) out)");
  return program.run(argc, argv, [](const mao::control::TelescopeProfile& profile, boost::asio::io_context&) {
    return [&](mao::service::ServiceShell& shell) { return mao::services::HomologyService(shell, profile); };
  });
}

#ifndef MAO_COMPOSITION_HOST  // mao-services runs run_homology beside others
int main(int argc, char** argv) { return mao::services::run_homology(argc, argv); }
#endif
