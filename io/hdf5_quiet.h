#pragma once
/// Silences HDF5's automatic error printing for one scope (shared by the
/// HDF5 writer/reader and the measured-data importer).

#include <hdf5.h>

namespace smasim::io::detail {

/// For the lifetime of one public call: HDF5 prints nothing to stderr (its
/// errors become Hdf5Error instead), and the caller's setting is restored
/// afterwards, so this module changes no process-wide state (but for
/// H5dont_atexit, below). Never throws,
/// so destructors can use it: if the setting cannot be read, it is left
/// alone (HDF5 may then print, but every error is still thrown).
class QuietHdf5 {
 public:
  QuietHdf5() noexcept {
    // The one process-wide HDF5 setting smasim makes, before the library
    // initialises (H5dont_atexit does not initialise it, and once it has
    // been initialised the call changes nothing): HDF5 1.10 must not run
    // its clean-up at exit. When H5Fclose fails (a full disk), H5F__dest
    // has already freed the file but leaves it in the ID table, and the
    // clean-up at exit closes it again and crashes (fixed upstream in
    // HDFGroup/hdf5#2291, HDF5 1.14). Nothing is lost: smasim closes every
    // file itself (the writer's destructor included) before it exits.
    (void)H5dont_atexit();  // fails only when already called: nothing to do
    saved_ = H5Eget_auto2(H5E_DEFAULT, &func_, &data_) >= 0 &&
             H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr) >= 0;
    (void)H5Eclear2(H5E_DEFAULT);  // start from an empty stack; harmless if it fails
  }
  ~QuietHdf5() {
    if (saved_) (void)H5Eset_auto2(H5E_DEFAULT, func_, data_);  // nothing to do if it fails
  }
  QuietHdf5(const QuietHdf5&) = delete;
  QuietHdf5& operator=(const QuietHdf5&) = delete;

 private:
  H5E_auto2_t func_ = nullptr;
  void* data_ = nullptr;
  bool saved_ = false;
};

}  // namespace smasim::io::detail
