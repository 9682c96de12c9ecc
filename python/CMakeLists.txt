# The Python package `mpmplan`: a pybind11 extension (mpmplan._core) over the library plus the
# pure-Python modules in python/mpmplan/*.py, assembled in <build>/python/mpmplan so that
# `PYTHONPATH=<build>/python python3 -c "import mpmplan"` works, and installed by cmake --install.
# See docs/python.md.

# Debian's interpreter, not a pyenv shim that may come first on PATH (its headers and NumPy are
# the apt ones the project depends on).
if(NOT DEFINED PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "Python interpreter of the mpmplan package")
endif()
find_package(pybind11 2.6 CONFIG REQUIRED)

set(MPM_PYTHON_PACKAGE_DIR ${CMAKE_BINARY_DIR}/python/mpmplan)
# Debian's layout: <prefix>/lib/python3/dist-packages (on sys.path for the prefix /usr).
set(MPM_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
  "Install folder of the mpmplan Python package, relative to CMAKE_INSTALL_PREFIX")

# NO_EXTRAS: no LTO (a slow link on a shared 2-core machine, nothing to gain for thin bindings).
pybind11_add_module(mpmplan_python MODULE NO_EXTRAS src/module.cpp src/bind_dataset.cpp
  src/bind_learning.cpp)
set_target_properties(mpmplan_python PROPERTIES
  OUTPUT_NAME _core
  LIBRARY_OUTPUT_DIRECTORY ${MPM_PYTHON_PACKAGE_DIR})
target_link_libraries(mpmplan_python PRIVATE mpm nlohmann_json::nlohmann_json mpm_warnings)

# Every python/mpmplan/*.py (also ones added later: CONFIGURE_DEPENDS re-globs at build time) is
# copied next to the extension whenever it changes.
file(GLOB MPM_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mpmplan/*.py)
set(MPM_PYTHON_COPIES)
foreach(src ${MPM_PYTHON_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${MPM_PYTHON_PACKAGE_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${MPM_PYTHON_PACKAGE_DIR}/${name}
    DEPENDS ${src}
    COMMENT "mpmplan: ${name}")
  list(APPEND MPM_PYTHON_COPIES ${MPM_PYTHON_PACKAGE_DIR}/${name})
endforeach()
add_custom_target(mpmplan_python_sources ALL DEPENDS ${MPM_PYTHON_COPIES})
add_dependencies(mpmplan_python mpmplan_python_sources)

install(TARGETS mpmplan_python LIBRARY DESTINATION ${MPM_PYTHON_INSTALL_DIR}/mpmplan)
install(FILES ${MPM_PYTHON_SOURCES} DESTINATION ${MPM_PYTHON_INSTALL_DIR}/mpmplan)

# The pytest suite (tests/python) against the build-tree package and the CLI of this build.
if(MPM_BUILD_TESTS)
  add_test(NAME python_pytest
    COMMAND ${PYTHON_EXECUTABLE} -m pytest ${CMAKE_SOURCE_DIR}/tests/python -q -p no:cacheprovider
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(python_pytest PROPERTIES
    TIMEOUT 300
    ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;MPM_CLI=$<TARGET_FILE:mpm_cli>;MPM_SOURCE_DIR=${CMAKE_SOURCE_DIR};MPM_BINARY_DIR=${CMAKE_BINARY_DIR};PYTHONDONTWRITEBYTECODE=1")
endif()
