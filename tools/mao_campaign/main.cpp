#include <iostream>

#include "runner.hpp"

int main(int argc, char** argv) { return mao::campaign::run_mao_campaign(argc, argv, std::cout, std::cerr); }
