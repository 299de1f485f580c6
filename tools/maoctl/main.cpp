#include <iostream>

#include "maoctl.hpp"

int main(int argc, char** argv) { return mao::maoctl::run_maoctl(argc, argv, std::cout, std::cerr); }
