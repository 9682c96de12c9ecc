// Python bindings: dataset (docs/dataset.md, docs/python.md). Thin calls into
// planning/dataset.hpp that pass the file's own text: the header line and each record's line,
// exactly as `mpm dataset` writes them, so that the package (python/mpmplan/dataset.py) can
// write the same bytes, locally or after gathering the records from Dask workers.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <string>
#include <vector>

#include "mpm/io/error.hpp"
#include "mpm/io/json.hpp"
#include "mpm/io/robot_yaml.hpp"
#include "mpm/planning/dataset.hpp"
#include "args.hpp"

namespace py = pybind11;

namespace {

using mpm::InputError;
namespace pl = mpm::planning;

// None: the embedded robot; a Model; or a robot-file path.
mpm::Model robot_arg(const py::object& robot) {
  if (robot.is_none()) return mpm::default_model();
  if (py::isinstance<mpm::Model>(robot)) {
    auto model = robot.cast<mpm::Model>();
    mpm::validate_model(model, "robot");
    return model;
  }
  return mpm::load_model(mpm_python::path_arg(robot, "robot"));
}

nlohmann::json header_arg(const std::string& text) {
  try {
    return nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw InputError("header", std::string("not JSON: ") + e.what());
  }
}

// The options of a header, checked against the robot it is solved with.
pl::DatasetOptions options_for(const nlohmann::json& header, const mpm::Model& model) {
  pl::DatasetOptions o = pl::dataset_options_from_json(header, "header");
  const std::string digest = mpm::model_digest(model);
  if (header["robot_digest"] != digest)
    throw InputError("robot", "digest " + digest + " differs from the dataset's " +
                                  header["robot_digest"].get<std::string>() + " (another robot)");
  return o;
}

std::vector<std::string> record_lines(const std::vector<pl::DatasetRecord>& records) {
  std::vector<std::string> lines;
  lines.reserve(records.size());
  for (const auto& r : records) lines.push_back(pl::dataset_record_to_json(r).dump());
  return lines;
}

}  // namespace

void bind_dataset(py::module_& m) {
  m.def(
      "_dataset_header",
      [](int count, std::uint64_t seed, int N, const std::string& weights, double time_limit, int shard_index,
         int shard_count, const py::object& robot) {
        pl::DatasetOptions o = pl::default_dataset_options();
        o.count = count;
        o.seed = seed;
        o.N = N;
        o.weights = pl::dataset_weights(weights);
        if (!std::isfinite(time_limit) || !(time_limit > 0))
          throw InputError("time_limit", "must be a positive number of seconds");
        o.solver.time_limit = time_limit;
        o.shard_index = shard_index;
        o.shard_count = shard_count;
        pl::check_dataset_options(o);
        return pl::dataset_header_json(robot_arg(robot), o).dump();
      },
      py::arg("count"), py::arg("seed"), py::arg("N"), py::arg("weights"), py::arg("time_limit"),
      py::arg("shard_index"), py::arg("shard_count"), py::arg("robot"),
      "The header line of a dataset file (`mpm dataset`'s first line) for these options.");
  m.def(
      "_generate_dataset",
      [](const std::string& header, const py::object& robot, int threads) {
        const mpm::Model model = robot_arg(robot);
        pl::DatasetOptions o = options_for(header_arg(header), model);
        o.threads = threads;
        pl::Dataset d;
        {
          py::gil_scoped_release release;
          d = pl::generate_dataset(model, o);
        }
        return record_lines(d.records);
      },
      py::arg("header"), py::arg("robot"), py::arg("threads") = 0,
      "Solves every record of the header's shard on `threads` threads (0: every core); returns\n"
      "their lines (the file's), sorted by index.");
  m.def(
      "_solve_dataset_records",
      [](const std::string& header, const py::object& robot, const std::vector<int>& indices) {
        const mpm::Model model = robot_arg(robot);
        const pl::DatasetOptions o = options_for(header_arg(header), model);
        for (int i : indices)
          if (i < 0 || i >= o.count)
            throw InputError("indices", "record " + std::to_string(i) + " outside 0.." + std::to_string(o.count - 1));
        std::vector<pl::DatasetRecord> records;
        {
          py::gil_scoped_release release;
          for (int i : indices) records.push_back(pl::solve_dataset_record(model, o, i));
        }
        return record_lines(records);
      },
      py::arg("header"), py::arg("robot"), py::arg("indices"),
      "Solves the given records one after another in this thread (a Dask task's work); returns\n"
      "their lines in the order given.");
  m.def(
      "_read_dataset",
      [](const py::object& path) {
        const pl::Dataset d = pl::read_dataset(mpm_python::path_arg(path, "path"));
        const std::string text = pl::dataset_text(d);
        return py::make_tuple(text.substr(0, text.find('\n')), record_lines(d.records));
      },
      py::arg("path"), "Reads and checks a dataset file: (header line, record lines).");
}
