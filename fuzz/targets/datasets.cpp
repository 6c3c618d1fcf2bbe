// SPDX-License-Identifier: BSD-3-Clause
// The binary and text dataset readers of data/readers.h. The first byte picks the reader (and so
// the file's extension); the rest is the file: LSP joints.mat, MPII HDF5, MPII's release .mat,
// SPIN .npz, Human3.6M HDF5, MPI-INF-3DHP camera.calibration, mocap .npz / .h5. Each result goes
// through Annotations::validate (the shapes every reader promises).
#include <cstddef>
#include <cstdint>

#include "fuzz_util.h"
#include "smplcap/data/readers.h"

using namespace smplcap::data;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const int which = data[0] % 8;
  static const char* const kExt[8] = {"_joints.mat", "_mpii.h5", "_release.mat", "_spin.npz",
                                      "_h36m.h5", "_camera.calibration", "_mocap.npz", "_mocap.h5"};
  const std::string& path = smplcap::fuzz::input_file(data + 1, size - 1, kExt[which]);
  SMPLCAP_FUZZ_EXPECT_CLEAN({
    ReaderOptions o;
    o.skip_bad(true);
    switch (which) {
      case 0: read_lsp(path, o).validate(); break;
      case 1: read_mpii_h5(path, o).validate(); break;
      case 2: read_mpii_mat(path, o, /*include_test=*/true).validate(); break;
      case 3: read_spin_npz(path, o, "spin").validate(); break;
      case 4: read_h36m(path, o).validate(); break;
      case 5: (void)read_mpi_inf_3dhp_calibration(path); break;
      default: (void)read_mocap(path).size(); break;
    }
  });
  return 0;
}
