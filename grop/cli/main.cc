#include "grop/cli/commands.h"

int main(int argc, char** argv) {
  return grop::cli::Main(argc, argv);
}
