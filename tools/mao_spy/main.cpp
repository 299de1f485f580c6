#include <iostream>

#include "spy.hpp"

int main(int argc, char** argv) { return mao::spy::run_spy(argc, argv, std::cout, std::cerr); }
