#include <iostream>

#include "recorder.hpp"

int main(int argc, char** argv) {
  return mao::record::run_mao_record(argc, argv, std::cout, std::cerr);
}
