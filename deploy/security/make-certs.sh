#!/usr/bin/env bash
# DDS Security files for armada runs (Cyclone DDS's built-in authentication, access-control
# and cryptography plugins), made with openssl:
#
#   OUTDIR/identity_ca.pem, permissions_ca.pem   the CA (prime256v1) that signs identities and documents
#   OUTDIR/governance.xml, governance.p7s        domains 0..230 (the access-control plugin refuses to parse a range past 230): no unauthenticated participants,
#                                                join access control, every topic's discovery,
#                                                liveliness, metadata and data encrypted
#   OUTDIR/SERVICE/cert.pem, key.pem             one identity per service: leader, topology, logger,
#                                                plant-1..N, follower-1..N, orchestrator (the launcher)
#   OUTDIR/SERVICE/permissions.xml, .p7s         its grant (subject CN=SERVICE,O=armada,C=NL): publish
#                                                only the topics the service catalog says it writes
#                                                (`armada catalog SCENARIO --json`, or every topic a
#                                                run of N followers may have: `armada catalog
#                                                --followers N --json`), subscribe to any; signed by the CA
#   OUTDIR/rogue/...                             for the tests: a forged follower-1 whose identity,
#                                                permissions and governance are signed by ANOTHER CA
#
# usage: deploy/security/make-certs.sh OUTDIR [--scenario FILE | --followers N] [--armada BIN] [--days D]
#   --scenario FILE  grants for that scenario's run (its catalog)
#   --followers N    grants for any run of N followers (default 4)
#   --armada BIN     the armada executable (default: $ARMADA, else build/bin/armada of this
#                    checkout, else armada on PATH)
# Then: armada run SCENARIO --out DIR --secure OUTDIR, or `security: {dir: OUTDIR}` in the
# scenario (each service picks OUTDIR/$ARMADA_SERVICE/, which armada sets per service).
# Keep OUTDIR/ca/ (the CA's private key) off the run machines: they need only the rest.
set -euo pipefail

usage() { echo "usage: $0 OUTDIR [--scenario FILE | --followers N] [--armada BIN] [--days D]" >&2; exit 2; }
[ $# -ge 1 ] || usage
out=$1; shift
followers=4
scenario=
days=3650
here=$(cd "$(dirname "$0")/../.." && pwd)
armada=${ARMADA:-}
while [ $# -gt 0 ]; do
  case "$1" in
    --followers) followers=$2; shift 2 ;;
    --scenario) scenario=$(cd "$(dirname "$2")" && pwd)/$(basename "$2"); shift 2 ;;
    --armada) armada=$2; shift 2 ;;
    --days) days=$2; shift 2 ;;
    *) usage ;;
  esac
done
[[ "$followers" =~ ^[1-9][0-9]*$ ]] || { echo "--followers must be a positive integer" >&2; exit 2; }
command -v openssl >/dev/null || { echo "openssl is missing (apt-get install openssl)" >&2; exit 1; }
command -v python3 >/dev/null || { echo "python3 is missing (apt-get install python3)" >&2; exit 1; }
if [ -z "$armada" ]; then
  if [ -x "$here/build/bin/armada" ]; then armada=$here/build/bin/armada; else armada=$(command -v armada || true); fi
fi
[ -n "$armada" ] && [ -x "$armada" ] || { echo "make-certs: no armada executable (build it, or pass --armada BIN)" >&2; exit 1; }
# The service catalog: who writes which topic (the grants come from it, never by hand).
if [ -n "$scenario" ]; then catalog_json=$("$armada" catalog "$scenario" --json)
else catalog_json=$("$armada" catalog --followers "$followers" --json); fi

mkdir -p "$out/ca"
out=$(cd "$out" && pwd)
cd "$out"
not_before=$(date -u +%Y-%m-%dT%H:%M:%S -d '-1 day')
not_after=$(date -u +%Y-%m-%dT%H:%M:%S -d "+${days} days")

# make_ca DIR CN: a self-signed CA (EC prime256v1) DIR/ca.key, DIR/ca.pem.
make_ca() {
  openssl ecparam -name prime256v1 -genkey -noout -out "$1/ca.key" 2>/dev/null
  openssl req -x509 -new -key "$1/ca.key" -sha256 -days "$days" -subj "/C=NL/O=armada/CN=$2" -out "$1/ca.pem"
}

# identity NAME CADIR: NAME/key.pem and NAME/cert.pem with subject C=NL, O=armada, CN=NAME.
identity() {
  mkdir -p "$1"
  openssl ecparam -name prime256v1 -genkey -noout -out "$1/key.pem.tmp" 2>/dev/null
  openssl pkcs8 -topk8 -nocrypt -in "$1/key.pem.tmp" -out "$1/key.pem"
  rm -f "$1/key.pem.tmp"
  openssl req -new -key "$1/key.pem" -subj "/C=NL/O=armada/CN=$1" -out "$1/cert.csr"
  openssl x509 -req -in "$1/cert.csr" -CA "$2/ca.pem" -CAkey "$2/ca.key" -CAcreateserial -sha256 -days "$days" \
    -out "$1/cert.pem" 2>/dev/null
  rm -f "$1/cert.csr"
  chmod 600 "$1/key.pem"
}

# sign_doc IN OUT CADIR: S/MIME signature (clear text) as Cyclone's access control reads it.
sign_doc() { openssl smime -sign -text -in "$1" -out "$2" -signer "$3/ca.pem" -inkey "$3/ca.key"; }

topics_xml() { for t in "$@"; do printf '            <topic>%s</topic>\n' "$t"; done; }

# permissions NAME CADIR TOPIC...: NAME may publish TOPIC... and subscribe to everything.
permissions() {
  local name=$1 cadir=$2; shift 2
  cat > "$name/permissions.xml" <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${name}">
      <subject_name>CN=${name},O=armada,C=NL</subject_name>
      <validity><not_before>${not_before}</not_before><not_after>${not_after}</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
        <publish>
          <topics>
$(topics_xml "$@")
          </topics>
          <partitions><partition>*</partition></partitions>
        </publish>
        <subscribe>
          <topics><topic>*</topic></topics>
          <partitions><partition>*</partition></partitions>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
XML
  sign_doc "$name/permissions.xml" "$name/permissions.p7s" "$cadir"
}

make_ca ca "armada CA"
cp ca/ca.pem identity_ca.pem
cp ca/ca.pem permissions_ca.pem

cat > governance.xml <<XML
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
XML
sign_doc governance.xml governance.p7s ca

# One identity per service of the catalog, granted to publish exactly its outputs.
services=0
while IFS=' ' read -r name topics; do
  # shellcheck disable=SC2086 # topics are names without spaces, one argument each
  identity "$name" ca; permissions "$name" ca $topics
  services=$((services + 1))
done < <(printf '%s' "$catalog_json" | python3 -c '
import json, sys
for s in json.load(sys.stdin)["services"]:
    print(s["name"], " ".join(s["outputs"]))')

# The rogue: a complete security folder of its own (OUTDIR/rogue, used like OUTDIR with
# ARMADA_SERVICE=follower-1): an identity that claims to be follower-1, a grant for every
# topic and a governance like the run's, all signed by a CA that the run does not trust.
mkdir -p rogue/ca
make_ca rogue/ca "rogue CA"
cp rogue/ca/ca.pem rogue/identity_ca.pem
cp rogue/ca/ca.pem rogue/permissions_ca.pem
sign_doc governance.xml rogue/governance.p7s rogue/ca
( cd rogue && identity follower-1 ca && permissions follower-1 ca '*' )

echo "make-certs: CA, governance and $services identities (+ rogue) in $out"
