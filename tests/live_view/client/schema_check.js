// A small JSON Schema check (the subset Foxglove's schemas use: type,
// properties, required, items, enum/oneOf const, minimum/maximum), strict
// about extra fields: a message field that Foxglove's schema does not name
// is an error (the names must match exactly).
"use strict";

function typeOk(type, v) {
  switch (type) {
    case "object": return v !== null && typeof v === "object" && !Array.isArray(v);
    case "array": return Array.isArray(v);
    case "string": return typeof v === "string";
    case "number": return typeof v === "number" && Number.isFinite(v);
    case "integer": return Number.isInteger(v);
    case "boolean": return typeof v === "boolean";
    default: return true;
  }
}

function validate(schema, value, path, errors = []) {
  if (schema.type && !typeOk(schema.type, value)) {
    errors.push(`${path}: expected ${schema.type}, got ${JSON.stringify(value)?.slice(0, 60)}`);
    return errors;
  }
  if (schema.oneOf && schema.oneOf.every((o) => "const" in o) && !schema.oneOf.some((o) => o.const === value))
    errors.push(`${path}: ${value} is not one of ${schema.oneOf.map((o) => o.const).join(",")}`);
  if (schema.enum && !schema.enum.includes(value)) errors.push(`${path}: ${value} not in enum`);
  if (typeof value === "number") {
    if (schema.minimum !== undefined && value < schema.minimum) errors.push(`${path}: ${value} < ${schema.minimum}`);
    if (schema.maximum !== undefined && value > schema.maximum) errors.push(`${path}: ${value} > ${schema.maximum}`);
  }
  if (schema.type === "object" && schema.properties) {
    for (const r of schema.required || []) if (!(r in value)) errors.push(`${path}: missing required field "${r}"`);
    for (const [k, v] of Object.entries(value)) {
      if (!(k in schema.properties)) errors.push(`${path}: field "${k}" is not in ${schema.title || "the schema"}`);
      else validate(schema.properties[k], v, `${path}.${k}`, errors);
    }
  }
  if (schema.type === "array" && schema.items) value.forEach((v, i) => validate(schema.items, v, `${path}[${i}]`, errors));
  return errors;
}

module.exports = { validate };
