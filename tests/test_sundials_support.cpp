// SundialsWorkspace (solver/sundials_support.h), the one owner of an
// integrator's SUNDIALS objects: set-up failures name the call, the return
// code in words and the package's own message, for IDA and for CVODE;
// the objects it hands out are usable and survive a move. That nothing
// leaks, on the normal path and on a throw mid-set-up, is checked by
// running this executable under valgrind (see the commit message).
#include <gtest/gtest.h>

#include <cvode/cvode.h>
#include <ida/ida.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <string>
#include <utility>

#include "solver/setup_error.h"
#include "solver/sundials_support.h"

using namespace smasim::solver;

namespace {

/// The message of the SolverSetupError `f` throws, or "" if it throws none.
template <class F>
std::string setup_error_of(F&& f) {
  try {
    f();
  } catch (const SolverSetupError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SundialsWorkspace, CheckNamesTheCallTheCodeAndIdasMessage) {
  SundialsWorkspace ida(ida_package());
  void* memory = ida.adopt_memory(IDACreate(ida.context()), "IDACreate");
  ASSERT_NE(memory, nullptr);
  EXPECT_NO_THROW(ida.check(IDA_SUCCESS, "IDASetMaxOrd"));
  EXPECT_NO_THROW(ida.check(IDA_WARNING, "IDASolve"));  // positive codes are warnings
  // IDA rejects a maximum order of 0 with IDA_ILL_INPUT and says why
  // through the error handler the workspace installed.
  const std::string message =
      setup_error_of([&] { ida.check(IDASetMaxOrd(memory, 0), "IDASetMaxOrd"); });
  EXPECT_EQ(message.rfind("IDA set-up: IDASetMaxOrd failed with IDA_ILL_INPUT: IDA/IDASetMaxOrd: ", 0),
            0u)
      << message;
  EXPECT_NE(message.find("maxord <= 0 illegal"), std::string::npos) << message;
  ida.clear_last_error();
  EXPECT_EQ(ida.last_error(), "");
  EXPECT_EQ(ida.flag_name(IDA_CONV_FAIL), "IDA_CONV_FAIL");
}

TEST(SundialsWorkspace, CheckNamesTheCallTheCodeAndCvodesMessage) {
  SundialsWorkspace cvode(cvode_package());
  void* memory = cvode.adopt_memory(CVodeCreate(CV_BDF, cvode.context()), "CVodeCreate");
  const std::string message =
      setup_error_of([&] { cvode.check(CVodeSetMaxOrd(memory, 0), "CVodeSetMaxOrd"); });
  EXPECT_EQ(message.rfind("CVODE set-up: CVodeSetMaxOrd failed with CV_ILL_INPUT: CVODE/CVodeSetMaxOrd: ",
                          0),
            0u)
      << message;
  EXPECT_EQ(cvode.flag_name(CV_CONV_FAILURE), "CV_CONV_FAILURE");
}

TEST(SundialsWorkspace, RefusesAMissingOrSecondMemoryBlock) {
  SundialsWorkspace ida(ida_package());
  EXPECT_EQ(setup_error_of([&] { ida.adopt_memory(nullptr, "IDACreate"); }),
            "IDA set-up: IDACreate failed");
  ida.adopt_memory(IDACreate(ida.context()), "IDACreate");
  // The second block is freed by the workspace (valgrind: no leak).
  EXPECT_EQ(setup_error_of([&] { ida.adopt_memory(IDACreate(ida.context()), "IDACreate"); }),
            "IDA set-up: IDACreate: the workspace holds a memory block already");
}

TEST(SundialsWorkspace, HandsOutZeroedVectorsAndASquareDenseSolver) {
  SundialsWorkspace cvode(cvode_package());
  N_Vector x = cvode.new_vector(3);
  ASSERT_EQ(N_VGetLength_Serial(x), 3);
  for (double v : as_span(x)) EXPECT_EQ(v, 0.0);
  cvode.create_dense_linear_solver(x);
  ASSERT_NE(cvode.matrix(), nullptr);
  ASSERT_NE(cvode.linear_solver(), nullptr);
  EXPECT_EQ(SUNDenseMatrix_Rows(cvode.matrix()), 3);
  EXPECT_EQ(SUNDenseMatrix_Columns(cvode.matrix()), 3);
  EXPECT_EQ(setup_error_of([&] { cvode.create_dense_linear_solver(x); }),
            "CVODE set-up: the dense linear solver exists already");
  // What it hands out is what CVODE accepts.
  void* memory = cvode.adopt_memory(CVodeCreate(CV_BDF, cvode.context()), "CVodeCreate");
  cvode.check(CVodeInit(memory, [](realtype, N_Vector, N_Vector xdot, void*) {
                N_VConst(0.0, xdot);
                return 0;
              }, 0.0, x),
              "CVodeInit");
  EXPECT_NO_THROW(
      cvode.check(CVodeSetLinearSolver(memory, cvode.linear_solver(), cvode.matrix()),
                  "CVodeSetLinearSolver"));
}

TEST(SundialsWorkspace, AMoveKeepsTheObjectsAndTheErrorMessages) {
  SundialsWorkspace first(ida_package());
  const SUNContext context = first.context();
  void* memory = first.adopt_memory(IDACreate(context), "IDACreate");
  SundialsWorkspace second(std::move(first));
  EXPECT_EQ(second.context(), context);
  EXPECT_EQ(second.memory(), memory);
  // IDA still writes its messages where the moved-to workspace reads them.
  EXPECT_NE(setup_error_of([&] { second.check(IDASetMaxOrd(memory, 0), "IDASetMaxOrd"); })
                .find("maxord <= 0 illegal"),
            std::string::npos);
  EXPECT_NE(second.last_error().find("IDASetMaxOrd"), std::string::npos);
}
