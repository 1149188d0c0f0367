#!/usr/bin/env bash
# Development PKI for the exotune link's DDS Security (issue 5), with openssl only.
#
#   app/link/make-dev-pki.sh OUT_DIR
#
# Writes, in OUT_DIR (the layout SecurityFiles::FromPkiDir reads):
#   ca.pem ca.key                    the clinic CA (identity and permissions CA)
#   governance.p7s                   assets/dds/governance.xml signed by the CA
#   device.cert.pem device.key.pem device.permissions.p7s
#   console.cert.pem console.key.pem console.permissions.p7s
#   observer.cert.pem observer.key.pem observer.permissions.p7s
#   foreign/...                      a second, unrelated CA with its own console
#                                    identity, governance and permissions (negative test)
# Keys are EC prime256v1 (STACK.md: the handshake is faster than RSA). Development only:
# the CA key sits next to the certificates; a clinic keeps its CA key offline.
set -euo pipefail
OUT="${1:?usage: make-dev-pki.sh OUT_DIR}"
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
ASSETS="$HERE/../../assets/dds"
command -v openssl >/dev/null || { echo "make-dev-pki: openssl not found" >&2; exit 1; }
mkdir -p "$OUT"
OUT="$(cd "$OUT" && pwd)"

NOT_BEFORE="$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)"
NOT_AFTER="$(date -u -d '+10 years' +%Y-%m-%dT%H:%M:%S)"

topics() {  # topics TAG name...
  local tag="$1"; shift
  printf '        <%s>\n          <topics>\n' "$tag"
  for t in "$@"; do printf '            <topic>%s</topic>\n' "$t"; done
  printf '          </topics>\n        </%s>\n' "$tag"
}

rules_for() {
  case "$1" in
    device)
      topics publish exotune_telemetry exotune_status exotune_params exotune_ack
      topics subscribe exotune_command ;;
    console)
      topics publish exotune_command
      topics subscribe exotune_telemetry exotune_status exotune_params exotune_ack ;;
    observer)
      topics subscribe exotune_telemetry exotune_status ;;
    *) echo "make-dev-pki: unknown role $1" >&2; exit 1 ;;
  esac
}

make_ca() {  # make_ca DIR CN
  local dir="$1" cn="$2"
  mkdir -p "$dir"
  openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 -out "$dir/ca.key" 2>/dev/null
  openssl req -x509 -new -key "$dir/ca.key" -sha256 -days 3650 \
    -subj "/C=NL/O=exotune/CN=$cn" -out "$dir/ca.pem"
  openssl smime -sign -text -in "$ASSETS/governance.xml" -out "$dir/governance.p7s" \
    -signer "$dir/ca.pem" -inkey "$dir/ca.key"
}

make_identity() {  # make_identity DIR NAME ROLE
  local dir="$1" name="$2" role="$3"
  openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:prime256v1 \
    -out "$dir/$name.key.pem" 2>/dev/null
  openssl req -new -key "$dir/$name.key.pem" -subj "/C=NL/O=exotune/CN=$name" \
    -out "$dir/$name.csr"
  openssl x509 -req -in "$dir/$name.csr" -CA "$dir/ca.pem" -CAkey "$dir/ca.key" \
    -CAcreateserial -days 3650 -sha256 -out "$dir/$name.cert.pem" 2>/dev/null
  rm -f "$dir/$name.csr"
  local rules; rules="$(rules_for "$role")"
  RULES="$rules" awk -v grant="$name" -v subject="CN=$name,O=exotune,C=NL" \
      -v nb="$NOT_BEFORE" -v na="$NOT_AFTER" '
    { gsub("@GRANT@", grant); gsub("@SUBJECT@", subject); gsub("@NOT_BEFORE@", nb);
      gsub("@NOT_AFTER@", na);
      if ($0 ~ /@RULES@/) { print ENVIRON["RULES"]; next } print }' \
    "$ASSETS/permissions.xml.in" >"$dir/$name.permissions.xml"
  openssl smime -sign -text -in "$dir/$name.permissions.xml" -out "$dir/$name.permissions.p7s" \
    -signer "$dir/ca.pem" -inkey "$dir/ca.key"
}

make_ca "$OUT" exotune-dev-clinic-ca
make_identity "$OUT" device device
make_identity "$OUT" console console
make_identity "$OUT" observer observer
make_ca "$OUT/foreign" other-clinic-ca
make_identity "$OUT/foreign" console console
chmod 600 "$OUT"/*.key* "$OUT"/foreign/*.key*
echo "make-dev-pki: wrote $OUT (CA, governance, device/console/observer, foreign/console)" >&2
