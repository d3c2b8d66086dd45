# Debian's libceres-dev was built on a machine with ATLAS: its exported Ceres::ceres target lists
# libf77blas and libatlas next to the reference libblas/liblapack. Linked as given, every etsdre
# library records ATLAS as a direct dependency, and the dynamic loader then binds dgemm_ and its
# kin to ATLAS's kernels, whose results depend on the alignment of the heap blocks they receive:
# one Monte Carlo run differed between 1 and 2 threads. This drops the ATLAS entries, so the BLAS
# and LAPACK symbols resolve to the generic libraries FindLAPACK found (BLA_VENDOR Generic).
function(etsdre_drop_optimized_blas target)
  if(NOT TARGET ${target})
    return()
  endif()
  get_target_property(aliased ${target} ALIASED_TARGET)
  if(aliased)
    set(target ${aliased})
  endif()
  get_target_property(libs ${target} INTERFACE_LINK_LIBRARIES)
  if(NOT libs)
    return()
  endif()
  set(kept "")
  set(dropped "")
  foreach(lib IN LISTS libs)
    if(lib MATCHES "(^|/)lib(f77blas|cblas|atlas|lapack_atlas|ptf77blas|ptcblas|satlas|tatlas)\\.(so|a)")
      list(APPEND dropped "${lib}")
    else()
      list(APPEND kept "${lib}")
    endif()
  endforeach()
  if(dropped)
    set_target_properties(${target} PROPERTIES INTERFACE_LINK_LIBRARIES "${kept}")
    message(STATUS "etsdre: dropped ${dropped} from ${target}'s link interface")
  endif()
endfunction()
