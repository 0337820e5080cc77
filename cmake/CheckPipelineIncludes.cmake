# The pipeline library stands below the tools and the viewer (engine <- host <- pipeline <- tools,
# viewer): no file under pipeline/ may include a header of tools/ or viewer/ (by a path into them, by
# the name of a header they hold, or through the viewer's generated <hewmesh/view/...>), nor CLI11,
# whose command line belongs to the tools.
#
# Used two ways:
#   include(CheckPipelineIncludes); hewmesh_check_pipeline_includes(<pipeline dir> <source dir>)   at configure time
#   cmake -DPIPELINE_DIR=<pipeline dir> -DSOURCE_DIR=<source dir> -P cmake/CheckPipelineIncludes.cmake   as a script (the test)
# Either fails with one line per offending include: file, the include, and the rule it breaks.

function(hewmesh_check_pipeline_includes pipeline_dir source_dir)
  get_filename_component(pipeline_dir ${pipeline_dir} ABSOLUTE)
  get_filename_component(source_dir ${source_dir} ABSOLUTE)
  # Header names the layers above hold (tools/hewmesh/terminal.h, viewer/src/session.h, ...).
  file(GLOB_RECURSE above_headers ${source_dir}/tools/*.h ${source_dir}/viewer/*.h)
  set(above_names "")
  foreach(h IN LISTS above_headers)
    get_filename_component(n ${h} NAME)
    list(APPEND above_names ${n})
  endforeach()
  file(GLOB_RECURSE files ${pipeline_dir}/*.h ${pipeline_dir}/*.cpp)
  set(errors "")
  foreach(f IN LISTS files)
    file(STRINGS ${f} includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]")
    get_filename_component(dir ${f} DIRECTORY)
    foreach(line IN LISTS includes)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*[<\"]([^>\"]+)[>\"].*$" "\\1" inc "${line}")
      get_filename_component(name ${inc} NAME)
      list(FIND above_names ${name} above)
      if(inc MATCHES "(^|/)(tools|viewer)/")
        string(APPEND errors "${f}: includes ${inc}, a path into the tools or the viewer, which stand above the pipeline\n")
      elseif(inc MATCHES "^hewmesh/view/")
        string(APPEND errors "${f}: includes <${inc}>, the viewer's header, which stands above the pipeline\n")
      elseif(inc MATCHES "^CLI/")
        string(APPEND errors "${f}: includes <${inc}>; command-line parsing belongs to the tools\n")
      elseif(NOT inc MATCHES "/" AND NOT EXISTS ${dir}/${inc} AND above GREATER -1)
        string(APPEND errors "${f}: includes ${inc}, a header of the tools or the viewer, which stand above the pipeline\n")
      endif()
    endforeach()
  endforeach()
  if(errors)
    message(FATAL_ERROR "pipeline layering broken:\n${errors}")
  endif()
endfunction()

if(CMAKE_SCRIPT_MODE_FILE AND DEFINED PIPELINE_DIR AND DEFINED SOURCE_DIR)
  hewmesh_check_pipeline_includes(${PIPELINE_DIR} ${SOURCE_DIR})
  message(STATUS "pipeline layering ok")
endif()
