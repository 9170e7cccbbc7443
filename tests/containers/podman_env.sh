# Sourced: podman_env.sh DIR. Points podman, buildah and podman-compose at a
# private configuration and storage under DIR, so that the machine's own
# /etc/containers and /var/lib/containers are neither read nor written.
#   overlay: the kernel's, as root; vfs copies every layer (10x slower builds).
#   runc:    crun refuses cgroup hierarchies that mix v1 and v2 ("hybrid").
#   ulimits: without CAP_SYS_RESOURCE (some CI sandboxes drop it) the default
#            nofile of 1048576 cannot be set and every container fails to start.
#   cgroupfs, file events: there may be no systemd to ask.
#   no search registries: a short name can only be a local image.
pe_dir=${1:?usage: . podman_env.sh DIR}
mkdir -p "$pe_dir/storage" "$pe_dir/run" "$pe_dir/networks" "$pe_dir/tmp"
cat > "$pe_dir/containers.conf" <<EOF
[containers]
default_ulimits = ["nofile=20000:20000", "nproc=32768:32768"]
log_driver = "k8s-file"

[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
tmp_dir = "$pe_dir/tmp"

[network]
network_backend = "netavark"
network_config_dir = "$pe_dir/networks"
EOF
cat > "$pe_dir/storage.conf" <<EOF
[storage]
driver = "overlay"
graphroot = "$pe_dir/storage"
runroot = "$pe_dir/run"
EOF
cat > "$pe_dir/registries.conf" <<'EOF'
unqualified-search-registries = []
short-name-mode = "disabled"
EOF
export CONTAINERS_CONF=$pe_dir/containers.conf
export CONTAINERS_STORAGE_CONF=$pe_dir/storage.conf
export CONTAINERS_REGISTRIES_CONF=$pe_dir/registries.conf
# buildah reads its own variable for the registries file.
export REGISTRIES_CONFIG_PATH=$pe_dir/registries.conf
unset pe_dir
