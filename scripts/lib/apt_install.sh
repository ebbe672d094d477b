# Sourced by the scripts that install Debian packages (setup.sh, natural_backgrounds.sh,
# furniture_renders.sh): apt_install_missing PACKAGE... installs those not installed yet, through
# sudo unless run as root, non-interactively; nothing when all are there.
apt_install_missing() {
  local missing=() p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  ((${#missing[@]})) || return 0
  local sudo=""
  [[ $(id -u) -ne 0 ]] && sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
}
