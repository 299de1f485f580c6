#include <iostream>

#include "monitor.hpp"

int main(int argc, char** argv) {
  return mao::monitor::run_mao_monitor(argc, argv, std::cout, std::cerr);
}
