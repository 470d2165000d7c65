#include "runtime/program.h"

int main(int argc, char** argv) { return mugen::runtime::programMain(argc, argv); }
