#pragma once
/// What both SUNDIALS integrators share: a serial N_Vector seen as a
/// std::span, a return code in words, and `SundialsWorkspace`, the one
/// owner of an integrator's SUNDIALS objects, which also checks set-up
/// return codes the same way for IDA and CVODE.

#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include <cstdlib>
#include <memory>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace smasim::solver {

inline std::span<double> as_span(N_Vector v) {
  return {N_VGetArrayPointer_Serial(v), static_cast<std::size_t>(N_VGetLength_Serial(v))};
}

/// The name of a return code through the package's own lookup
/// (IDAGetReturnFlagName, CVodeGetReturnFlagName), which allocates it.
inline std::string flag_name(char* (*name_of)(long int), int flag) {
  char* name = name_of(flag);
  std::string s = name ? name : "unknown";
  std::free(name);
  return s;
}

/// The signature of IDAErrHandlerFn and CVErrHandlerFn.
using SundialsErrorHandler = void (*)(int error_code, const char* module, const char* function,
                                      char* message, void* data);

/// A SUNDIALS package as the workspace needs it: the name its set-up
/// messages start with, and the package's own functions for return-code
/// names, freeing its memory block and installing an error handler.
struct SundialsPackage {
  const char* name;                              ///< "IDA", "CVODE"
  char* (*return_flag_name)(long int);           ///< IDAGetReturnFlagName, CVodeGetReturnFlagName
  /// The linear-solver interface's codes (IDALS_*, CVLS_*), which are
  /// numbered apart from the package's: IDAGetLinReturnFlagName, …
  char* (*linear_flag_name)(long int);
  void (*free_memory)(void**);                   ///< IDAFree, CVodeFree
  int (*set_error_handler)(void*, SundialsErrorHandler, void*);  ///< IDASetErrHandlerFn, …
  const char* set_error_handler_call;            ///< its name, for the set-up message
};

/// IDA and CVODE as SundialsPackage (static: they outlive every workspace).
const SundialsPackage& ida_package();
const SundialsPackage& cvode_package();

/// Everything one integrator owns in SUNDIALS: the context, serial
/// vectors, a dense matrix with its dense linear solver, and the package's
/// memory block (IDACreate's or CVodeCreate's). They are freed in the
/// reverse order of creation, memory block first and context last, on
/// every path out, including an exception from a half-finished set-up
/// (STYLE.md: no manual create/free with leaks on early return).
///
/// The package's error handler writes its messages into `last_error()`,
/// which set-up failures (`check`) and the integrators' failure messages
/// quote. Move-constructible, not copyable; a moved-from workspace may
/// only be destroyed.
class SundialsWorkspace {
 public:
  /// Creates the context. `package` must outlive the workspace (those above
  /// do). Throws SolverSetupError if SUNContext_Create fails.
  explicit SundialsWorkspace(const SundialsPackage& package);
  SundialsWorkspace(SundialsWorkspace&&) noexcept = default;
  /// Member-wise assignment would free the old context before the old
  /// memory block that uses it.
  SundialsWorkspace& operator=(SundialsWorkspace&&) = delete;

  SUNContext context() const { return context_.get(); }

  /// A new serial vector of `length` zeros, owned here until destruction.
  /// Throws SolverSetupError ("out of memory").
  N_Vector new_vector(std::size_t length);

  /// Creates the dense matrix (n × n, n = the length of `like`) and
  /// SUNLinSol_Dense on it, once. Throws SolverSetupError if either fails
  /// or they exist already.
  void create_dense_linear_solver(N_Vector like);
  SUNMatrix matrix() const { return matrix_.get(); }
  SUNLinearSolver linear_solver() const { return linear_solver_.get(); }

  /// Takes ownership of the package's memory block, the result of
  /// `created_by` (IDACreate, CVodeCreate), and routes its error messages
  /// to last_error(). Throws SolverSetupError if it is null or the
  /// workspace holds one already (the new one is freed then).
  void* adopt_memory(void* memory, const char* created_by);
  void* memory() const { return memory_.get(); }

  /// Throws SolverSetupError("<package> set-up: <call> failed with
  /// <return code in words>[: <package's message>]") if flag < 0, SUNDIALS'
  /// failures; 0 and the positive warnings pass.
  void check(int flag, const char* call) const;
  /// The same for calls of the linear-solver interface (IDASetLinearSolver,
  /// IDASetJacFn, CVodeSetLinearSolver), whose codes have their own names.
  void check_linear(int flag, const char* call) const;

  /// The return code in words through the package's own lookup.
  std::string flag_name(int flag) const;

  /// The package's message of the last error ("module/function: message"),
  /// empty if none since clear_last_error().
  const std::string& last_error() const { return *last_error_; }
  void clear_last_error() { last_error_->clear(); }

 private:
  struct FreeContext {
    void operator()(SUNContext context) const noexcept { SUNContext_Free(&context); }
  };
  struct DestroyVector {
    void operator()(N_Vector v) const noexcept { N_VDestroy(v); }
  };
  struct DestroyMatrix {
    void operator()(SUNMatrix a) const noexcept { SUNMatDestroy(a); }
  };
  struct FreeLinearSolver {
    void operator()(SUNLinearSolver s) const noexcept { SUNLinSolFree(s); }
  };
  struct FreeMemory {
    void (*free_memory)(void**) = nullptr;
    void operator()(void* memory) const noexcept { free_memory(&memory); }
  };

  /// Throws SolverSetupError("<package> set-up: <what>").
  [[noreturn]] void fail(const std::string& what) const;
  static void record_error(int error_code, const char* module, const char* function, char* message,
                           void* data) noexcept;

  const SundialsPackage* package_;
  /// On the heap so that the error handler's pointer to it survives a move.
  std::unique_ptr<std::string> last_error_;
  // Members are destroyed bottom-up: this order is the teardown order.
  std::unique_ptr<std::remove_pointer_t<SUNContext>, FreeContext> context_;
  std::vector<std::unique_ptr<std::remove_pointer_t<N_Vector>, DestroyVector>> vectors_;
  std::unique_ptr<std::remove_pointer_t<SUNMatrix>, DestroyMatrix> matrix_;
  std::unique_ptr<std::remove_pointer_t<SUNLinearSolver>, FreeLinearSolver> linear_solver_;
  std::unique_ptr<void, FreeMemory> memory_;
};

}  // namespace smasim::solver
