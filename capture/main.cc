#include "capture/program.h"

int main(int argc, char** argv) { return mugen::capture::programMain(argc, argv); }
