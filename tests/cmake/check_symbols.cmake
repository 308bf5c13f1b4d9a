# ctest (and scripts/cortex-m7.sh): the estimator's compiled code obeys PX4's rules at the symbol
# level — no operator new/delete, no exception machinery, no RTTI, no iostream, no static
# initializers (a _GLOBAL__sub_I_ function is a constructor run before main).
#   cmake -DNM=<nm> "-DFILES=<objects or archives>" [-DMALLOC_ALLOWED=<object names>] -P this
# malloc/free: Eigen's blocked matrix product (GEMM) falls back to the heap for a workspace above
# EIGEN_STACK_ALLOCATION_LIMIT (128 KB); the known-shape fit's products (at most 28 × 31) never get
# there, but the fallback is compiled in. So malloc may be referenced from MALLOC_ALLOWED objects
# only (shape.cpp's); the run-time checks (test_no_alloc_estimator, test_shape's NoHeapAllocation, the
# Cortex-M7 heap guard) show it is never called.
execute_process(COMMAND ${NM} -A -S ${FILES} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${NM} failed: ${err}")
endif()
string(REPLACE "\n" ";" lines "${out}")
set(bad "")
set(n 0)
foreach(line IN LISTS lines)
  if(NOT line MATCHES "^(.*):( +|[0-9a-fA-F]+ ([0-9a-fA-F]+ )?)([A-Za-z]) ([^ ]+)$")
    continue()
  endif()
  set(where "${CMAKE_MATCH_1}")
  string(STRIP "${CMAKE_MATCH_3}" size)
  set(kind "${CMAKE_MATCH_4}")
  set(sym "${CMAKE_MATCH_5}")
  math(EXPR n "${n} + 1")
  if(kind STREQUAL "U" AND sym MATCHES "^(_Znw|_Zna|_Zdl|_Zda|__cxa_throw|__cxa_allocate_exception|__cxa_begin_catch|__gxx_personality|__dynamic_cast|_ZTI|_ZSt4cout|_ZSt4cerr|_ZSt4clog|_ZNSt8ios_base4Init)")
    list(APPEND bad "${where}: uses ${sym}")
  elseif(sym MATCHES "^_GLOBAL__sub_I_")
    # One instruction (a bare return) does nothing. GCC leaves such an empty one on aarch64, where
    # Eigen's NEON Complex.h declares `static uint64x2_t p2ul_CONJ_XOR = vld1q_u64(...)` and
    # the optimizer folds it to a constant.
    if(size STREQUAL "" OR NOT size MATCHES "^0*[0-4]$")
      list(APPEND bad "${where}: static initializer ${sym} (size 0x${size})")
    endif()
  elseif(kind STREQUAL "U" AND sym MATCHES "^(malloc|calloc|realloc|free)$")
    set(allowed FALSE)
    foreach(ok IN LISTS MALLOC_ALLOWED)
      if(where MATCHES "${ok}")
        set(allowed TRUE)
      endif()
    endforeach()
    if(NOT allowed)
      list(APPEND bad "${where}: uses ${sym}")
    endif()
  endif()
endforeach()
if(n EQUAL 0)
  message(FATAL_ERROR "no symbols read from ${FILES}")
endif()
if(bad)
  string(REPLACE ";" "\n  " bad "${bad}")
  message(FATAL_ERROR "the estimator breaks PX4's rules:\n  ${bad}")
endif()
message(STATUS "ok: ${n} symbols, no new/delete, exceptions, RTTI, iostream or static initializers")
