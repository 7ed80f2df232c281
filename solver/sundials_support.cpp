#include "solver/sundials_support.h"

#include <cvode/cvode.h>
#include <cvode/cvode_ls.h>
#include <ida/ida.h>
#include <ida/ida_ls.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "solver/setup_error.h"

namespace smasim::solver {

const SundialsPackage& ida_package() {
  static constexpr SundialsPackage ida{.name = "IDA",
                                       .return_flag_name = &IDAGetReturnFlagName,
                                       .linear_flag_name = &IDAGetLinReturnFlagName,
                                       .free_memory = &IDAFree,
                                       .set_error_handler = &IDASetErrHandlerFn,
                                       .set_error_handler_call = "IDASetErrHandlerFn"};
  return ida;
}

const SundialsPackage& cvode_package() {
  static constexpr SundialsPackage cvode{.name = "CVODE",
                                         .return_flag_name = &CVodeGetReturnFlagName,
                                         .linear_flag_name = &CVodeGetLinReturnFlagName,
                                         .free_memory = &CVodeFree,
                                         .set_error_handler = &CVodeSetErrHandlerFn,
                                         .set_error_handler_call = "CVodeSetErrHandlerFn"};
  return cvode;
}

SundialsWorkspace::SundialsWorkspace(const SundialsPackage& package)
    : package_(&package), last_error_(std::make_unique<std::string>()),
      memory_(nullptr, FreeMemory{package.free_memory}) {
  SUNContext context = nullptr;
  const int flag = SUNContext_Create(nullptr, &context);
  context_.reset(context);  // owned even if the flag says otherwise
  check(flag, "SUNContext_Create");
  if (!context_) fail("SUNContext_Create failed");
}

N_Vector SundialsWorkspace::new_vector(std::size_t length) {
  N_Vector v = N_VNew_Serial(static_cast<sunindextype>(length), context());
  if (!v) fail("out of memory");
  vectors_.emplace_back(v);
  N_VConst(0.0, v);
  return v;
}

void SundialsWorkspace::create_dense_linear_solver(N_Vector like) {
  if (matrix_) fail("the dense linear solver exists already");
  const sunindextype n = N_VGetLength_Serial(like);
  matrix_.reset(SUNDenseMatrix(n, n, context()));
  if (!matrix_) fail("SUNDenseMatrix failed");
  linear_solver_.reset(SUNLinSol_Dense(like, matrix_.get(), context()));
  if (!linear_solver_) fail("SUNLinSol_Dense failed");
}

void* SundialsWorkspace::adopt_memory(void* memory, const char* created_by) {
  if (!memory) fail(std::string(created_by) + " failed");
  if (memory_) {
    package_->free_memory(&memory);  // owned from here on, so freed here
    fail(std::string(created_by) + ": the workspace holds a memory block already");
  }
  memory_.reset(memory);
  check(package_->set_error_handler(memory, &SundialsWorkspace::record_error, last_error_.get()),
        package_->set_error_handler_call);
  return memory;
}

void SundialsWorkspace::check(int flag, const char* call) const {
  if (flag >= 0) return;
  fail(std::string(call) + " failed with " + flag_name(flag) +
       (last_error_->empty() ? "" : ": " + *last_error_));
}

void SundialsWorkspace::check_linear(int flag, const char* call) const {
  if (flag >= 0) return;
  fail(std::string(call) + " failed with " + solver::flag_name(package_->linear_flag_name, flag) +
       (last_error_->empty() ? "" : ": " + *last_error_));
}

void SundialsWorkspace::fail(const std::string& what) const {
  throw SolverSetupError(std::string(package_->name) + " set-up: " + what);
}

std::string SundialsWorkspace::flag_name(int flag) const {
  return solver::flag_name(package_->return_flag_name, flag);
}

void SundialsWorkspace::record_error(int, const char* module, const char* function, char* message,
                                     void* data) noexcept {
  // Called from C: nothing may propagate through SUNDIALS' frames.
  try {
    *static_cast<std::string*>(data) = std::string(module) + "/" + function + ": " + message;
  } catch (...) {
    static_cast<std::string*>(data)->clear();
  }
}

}  // namespace smasim::solver
