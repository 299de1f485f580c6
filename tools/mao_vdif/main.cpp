#include <iostream>

#include "vdif_tool.hpp"

int main(int argc, char** argv) { return mao::vdif_tool::run_mao_vdif(argc, argv, std::cout, std::cerr); }
