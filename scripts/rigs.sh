# Sourced by the scripts that run a rig (dry-run.sh, soak.sh): the design file of each rig.
#   design_file=$(design_file_for rig1dof-horizontal)   # configs/design-1dof.toml
design_file_for() {
  case "$1" in
    rig1dof-horizontal) echo configs/design-1dof.toml ;;
    rig1dof-vertical) echo configs/design-1dof-vertical.toml ;;
    rig2dof-horizontal) echo configs/design-2dof.toml ;;
    rig2dof-vertical) echo configs/design-2dof-vertical.toml ;;
    *) echo "unknown rig $1" >&2; return 2 ;;
  esac
}
