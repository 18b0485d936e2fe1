// The procc extension: starts the language server (`procc lsp`, over stdio) for .proc files.
// Highlighting comes from syntaxes/proc.tmLanguage.json and needs no server.
"use strict";

const vscode = require("vscode");
const { LanguageClient, TransportKind } = require("vscode-languageclient/node");

let client;

function serverOptions() {
  const config = vscode.workspace.getConfiguration("procc");
  const command = config.get("server.command", "procc");
  const args = config.get("server.args", ["lsp"]);
  return { command, args, transport: TransportKind.stdio };
}

async function activate(context) {
  const clientOptions = {
    documentSelector: [
      { scheme: "file", language: "proc" },
      { scheme: "untitled", language: "proc" },
    ],
  };
  client = new LanguageClient("procc", "procc language server", serverOptions(), clientOptions);
  context.subscriptions.push(
    vscode.workspace.onDidChangeConfiguration(async (event) => {
      if (event.affectsConfiguration("procc.server") && client) {
        await client.stop();
        client = new LanguageClient("procc", "procc language server", serverOptions(),
                                    clientOptions);
        await client.start();
      }
    }),
  );
  try {
    await client.start();
  } catch (err) {
    vscode.window.showErrorMessage(
      `procc: could not start the language server (${serverOptions().command} lsp): ${err}. ` +
      "Set procc.server.command to the procc executable.");
  }
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
