#!/usr/bin/env bash
# make_base.sh CACHE_DIR: the two base images docker/Dockerfile starts FROM,
# debian:12 and debian:12-slim, made by debootstrap from this machine's own
# apt sources, so that nothing comes from a registry. The root file systems
# are kept as tarballs in CACHE_DIR (a rerun only imports them); the images
# are tagged under docker.io/library/ because that is the name `FROM debian:12`
# resolves to, and the builds run with --pull=never, so a missing base is an
# error rather than a download.
set -euo pipefail
cache=${1:?usage: make_base.sh CACHE_DIR}
mkdir -p "$cache"
full=$cache/debian-12.tar
slim=$cache/debian-12-slim.tar

make_tarballs() {
  local root=$cache/rootfs
  rm -rf "$root"
  local mirror
  mirror=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/debian.sources 2>/dev/null || true)
  [ -n "$mirror" ] || mirror=$(awk '$1 == "deb" && $3 == "bookworm" {print $2; exit}' /etc/apt/sources.list 2>/dev/null || true)
  [ -n "$mirror" ] || mirror=http://deb.debian.org/debian
  echo "debootstrap bookworm from $mirror ..." >&2
  debootstrap --variant=minbase --components=main bookworm "$root" "$mirror" > "$cache/debootstrap.log" 2>&1 \
    || { tail -20 "$cache/debootstrap.log" >&2; exit 1; }
  # The images' apt reads the same sources as this machine (its mirror, its
  # security suite); only the Debian ones, no third-party repository.
  rm -f "$root/etc/apt/sources.list"
  if [ -f /etc/apt/sources.list.d/debian.sources ]; then
    cp /etc/apt/sources.list.d/debian.sources "$root/etc/apt/sources.list.d/debian.sources"
  else
    echo "deb $mirror bookworm main" > "$root/etc/apt/sources.list"
  fi
  # What Debian's own container images do: no recommends, no cached .debs.
  printf 'APT::Install-Recommends "false";\nAPT::Install-Suggests "false";\n' > "$root/etc/apt/apt.conf.d/90container"
  printf 'DPkg::Post-Invoke { "rm -f /var/cache/apt/archives/*.deb || true"; };\n' > "$root/etc/apt/apt.conf.d/91clean"
  rm -rf "$root/var/lib/apt/lists/"* "$root/var/cache/apt/"*.bin "$root/var/cache/apt/archives/"*.deb "$root/var/log/"*
  tar --numeric-owner -C "$root" -cf "$full.part" . && mv "$full.part" "$full"
  # -slim, as Debian makes it: no manuals, documentation or translations, now
  # or in what apt installs later.
  cat > "$root/etc/dpkg/dpkg.cfg.d/90slim" <<'EOF'
path-exclude /usr/share/doc/*
path-include /usr/share/doc/*/copyright
path-exclude /usr/share/man/*
path-exclude /usr/share/info/*
path-exclude /usr/share/locale/*
path-include /usr/share/locale/locale.alias
path-exclude /usr/share/lintian/*
EOF
  find "$root/usr/share/doc" -mindepth 1 -not -name copyright -not -type d -delete 2>/dev/null || true
  rm -rf "$root/usr/share/man/"* "$root/usr/share/info/"* "$root/usr/share/lintian/"*
  find "$root/usr/share/locale" -mindepth 1 -maxdepth 1 -not -name locale.alias -exec rm -rf {} + 2>/dev/null || true
  tar --numeric-owner -C "$root" -cf "$slim.part" . && mv "$slim.part" "$slim"
  rm -rf "$root"
}

[ -f "$full" ] && [ -f "$slim" ] || make_tarballs

import() {  # TARBALL NAME: imported again only when the image is missing
  podman image exists "$2" && return 0
  podman import -q --change 'CMD ["/bin/bash"]' "$1" "$2" > /dev/null
}
import "$full" docker.io/library/debian:12
import "$slim" docker.io/library/debian:12-slim
