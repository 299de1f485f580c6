#include <iostream>

#include "sim_tool.hpp"

int main(int argc, char** argv) { return mao::tools::run_mao_sim(argc, argv, std::cout, std::cerr); }
