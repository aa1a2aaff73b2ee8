// SPDX-License-Identifier: GPL-3.0-or-later
// Writes the test STEP part of engine/cad/step_test_util.h for the `cad info` contract test:
//   cad_step_writer OUT.step [MM|M|INCH]
// a 100 x 60 x 20 mm block with a Ø7 mm through-hole at the origin, chamfered 1 mm at the top.
#include <exception>
#include <iostream>

#include "engine/cad/step_test_util.h"

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3) {
    std::cerr << "usage: cad_step_writer OUT.step [MM|M|INCH]\n";
    return 2;
  }
  waymark::cad::testing::TestPartSpec spec;
  spec.chamfer_mm = 1.0;
  if (argc == 3) spec.unit = argv[2];
  try {
    waymark::cad::testing::WriteTestPartStep(argv[1], spec);
  } catch (const std::exception& error) {
    std::cerr << error.what() << "\n";
    return 1;
  }
  return 0;
}
