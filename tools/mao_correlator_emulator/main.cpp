// mao-correlator-emulator: VDIF frames for the EPL of the simulated world.
#include <iostream>

#include "emulator.hpp"

int main(int argc, char** argv) { return mao::tools::run_correlator_emulator(argc, argv, std::cout, std::cerr); }
