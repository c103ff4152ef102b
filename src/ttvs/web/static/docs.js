/* An offline reader of the app's OpenAPI schema: endpoints, parameters, request fields with
 * their constraints, responses. No library: the schema is the framework's own /openapi.json. */
"use strict";

const el = (tag, attrs = {}, ...kids) => {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  for (const k of kids) e.append(k);
  return e;
};

function resolve(spec, schema) {
  let s = schema || {};
  for (let i = 0; i < 8 && s.$ref; i++) {
    s = s.$ref.replace(/^#\//, "").split("/").reduce((o, k) => o[k], spec);
  }
  return s;
}

function typeOf(spec, s) {
  s = resolve(spec, s);
  if (s.anyOf) return s.anyOf.map((x) => typeOf(spec, x)).join(" | ");
  if (s.enum) return s.enum.map((x) => JSON.stringify(x)).join(" | ");
  if (s.type === "array") return `array of ${typeOf(spec, s.items)}`;
  if (s.title && !s.type) return s.title;
  return s.type || (s.properties ? "object" : "any");
}

function constraints(s) {
  const out = [];
  const names = { minimum: "≥", maximum: "≤", exclusiveMinimum: ">", exclusiveMaximum: "<",
                  minLength: "min length", maxLength: "max length", pattern: "pattern",
                  multipleOf: "multiple of" };
  const walk = (x) => {
    for (const [k, label] of Object.entries(names)) if (x[k] !== undefined) out.push(`${label} ${x[k]}`);
    (x.anyOf || []).forEach(walk);
  };
  walk(s);
  return out.join(", ");
}

function fieldsTable(spec, schema) {
  const s = resolve(spec, schema);
  if (!s.properties) return el("p", {}, typeOf(spec, s));
  const t = el("table", { class: "fields" },
    el("tr", {}, el("th", {}, "field"), el("th", {}, "type"), el("th", {}, "default"),
       el("th", {}, "constraints"), el("th", {}, "description")));
  for (const [name, p] of Object.entries(s.properties)) {
    const req = (s.required || []).includes(name);
    t.append(el("tr", {},
      el("td", {}, el("code", {}, name + (req ? " *" : ""))), el("td", {}, typeOf(spec, p)),
      el("td", {}, p.default === undefined ? "" : JSON.stringify(p.default)),
      el("td", {}, constraints(p)), el("td", {}, p.description || "")));
  }
  return t;
}

async function main() {
  const spec = await (await fetch("/openapi.json")).json();
  const root = document.getElementById("docs");
  root.textContent = "";
  root.append(el("section", {}, el("h2", {}, `${spec.info.title} ${spec.info.version}`),
                 el("pre", { class: "desc" }, spec.info.description || "")));
  for (const [path, ops] of Object.entries(spec.paths)) {
    for (const [method, op] of Object.entries(ops)) {
      const sec = el("section", { class: "op" },
        el("h3", {}, el("span", { class: `method ${method}` }, method.toUpperCase()), " ",
           el("code", {}, path)),
        el("p", {}, op.summary || ""));
      if (op.description) sec.append(el("pre", { class: "desc" }, op.description));
      if (op.parameters && op.parameters.length) {
        sec.append(el("h4", {}, "parameters"));
        sec.append(fieldsTable(spec, {
          properties: Object.fromEntries(op.parameters.map((p) => [`${p.name} (${p.in})`,
            { ...p.schema, description: p.description }])),
          required: op.parameters.filter((p) => p.required).map((p) => `${p.name} (${p.in})`),
        }));
      }
      const body = op.requestBody && op.requestBody.content;
      if (body) {
        for (const [ctype, media] of Object.entries(body)) {
          sec.append(el("h4", {}, `request body: ${ctype}`), fieldsTable(spec, media.schema));
        }
      }
      const resp = el("ul", {});
      for (const [code, r] of Object.entries(op.responses || {})) {
        const types = Object.keys(r.content || {}).join(", ");
        resp.append(el("li", {}, el("code", {}, code), ` ${r.description || ""} `,
                       el("small", {}, types)));
      }
      sec.append(el("h4", {}, "responses"), resp);
      root.append(sec);
    }
  }
}

main().catch((e) => { document.getElementById("docs").textContent = "cannot read the schema: " + e; });
