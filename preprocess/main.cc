#include "preprocess/program.h"

int main(int argc, char** argv) { return mugen::preprocess::programMain(argc, argv); }
