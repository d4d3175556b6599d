manifest_version: 1
command_line: [mppi_run, config/double_integrator.yaml, --seed, 5]
working_directory: /src
config_file: /src/config/double_integrator.yaml
seed: [1]
faults: ""
core: {version: 0.1.0, abi: 5, git_revision: unknown, git_dirty: false}
machine: {cpu: x, cores: 2}
plugins:
  - {instance: dynamics, role: dynamics, plugin: double_integrator, library: /lib/x.so, version: 1.0.0, sha256: 00}
config: "{}"
