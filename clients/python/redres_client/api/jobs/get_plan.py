from http import HTTPStatus
from typing import Any, cast
from urllib.parse import quote

import httpx

from ... import errors
from ...client import AuthenticatedClient, Client
from ...models.get_plan_accept_type_1 import GetPlanAcceptType1
from ...models.plan import Plan
from ...models.problem import Problem
from ...types import UNSET, Response, Unset


def _get_kwargs(
    id: str,
    *,
    accept: GetPlanAcceptType1 | None | Unset = UNSET,
    if_none_match: None | str | Unset = UNSET,
    accept_encoding: None | str | Unset = UNSET,
) -> dict[str, Any]:
    headers: dict[str, Any] = {}
    if not isinstance(accept, Unset):
        headers["Accept"] = accept

    if not isinstance(if_none_match, Unset):
        headers["If-None-Match"] = if_none_match

    if not isinstance(accept_encoding, Unset):
        headers["Accept-Encoding"] = accept_encoding

    _kwargs: dict[str, Any] = {
        "method": "get",
        "url": "/v1/jobs/{id}/plan".format(
            id=quote(str(id), safe=""),
        ),
    }

    _kwargs["headers"] = headers
    return _kwargs


def _parse_response(*, client: AuthenticatedClient | Client, response: httpx.Response) -> Any | Plan | Problem | None:
    if response.status_code == 200:
        response_200 = Plan.from_dict(response.json())

        return response_200

    if response.status_code == 304:
        response_304 = cast(Any, None)
        return response_304

    if response.status_code == 401:
        response_401 = Problem.from_dict(response.json())

        return response_401

    if response.status_code == 404:
        response_404 = Problem.from_dict(response.json())

        return response_404

    if response.status_code == 406:
        response_406 = Problem.from_dict(response.json())

        return response_406

    if response.status_code == 409:
        response_409 = Problem.from_dict(response.json())

        return response_409

    if response.status_code == 503:
        response_503 = Problem.from_dict(response.json())

        return response_503

    if client.raise_on_unexpected_status:
        raise errors.UnexpectedStatus(response.status_code, response.content)
    else:
        return None


def _build_response(
    *, client: AuthenticatedClient | Client, response: httpx.Response
) -> Response[Any | Plan | Problem]:
    return Response(
        status_code=HTTPStatus(response.status_code),
        content=response.content,
        headers=response.headers,
        parsed=_parse_response(client=client, response=response),
    )


def sync_detailed(
    id: str,
    *,
    client: AuthenticatedClient,
    accept: GetPlanAcceptType1 | None | Unset = UNSET,
    if_none_match: None | str | Unset = UNSET,
    accept_encoding: None | str | Unset = UNSET,
) -> Response[Any | Plan | Problem]:
    """The plan of a succeeded job.

    Args:
        id (str):
        accept (GetPlanAcceptType1 | None | Unset):
        if_none_match (None | str | Unset):
        accept_encoding (None | str | Unset):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[Any | Plan | Problem]
    """

    kwargs = _get_kwargs(
        id=id,
        accept=accept,
        if_none_match=if_none_match,
        accept_encoding=accept_encoding,
    )

    response = client.get_httpx_client().request(
        **kwargs,
    )

    return _build_response(client=client, response=response)


def sync(
    id: str,
    *,
    client: AuthenticatedClient,
    accept: GetPlanAcceptType1 | None | Unset = UNSET,
    if_none_match: None | str | Unset = UNSET,
    accept_encoding: None | str | Unset = UNSET,
) -> Any | Plan | Problem | None:
    """The plan of a succeeded job.

    Args:
        id (str):
        accept (GetPlanAcceptType1 | None | Unset):
        if_none_match (None | str | Unset):
        accept_encoding (None | str | Unset):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Any | Plan | Problem
    """

    return sync_detailed(
        id=id,
        client=client,
        accept=accept,
        if_none_match=if_none_match,
        accept_encoding=accept_encoding,
    ).parsed


async def asyncio_detailed(
    id: str,
    *,
    client: AuthenticatedClient,
    accept: GetPlanAcceptType1 | None | Unset = UNSET,
    if_none_match: None | str | Unset = UNSET,
    accept_encoding: None | str | Unset = UNSET,
) -> Response[Any | Plan | Problem]:
    """The plan of a succeeded job.

    Args:
        id (str):
        accept (GetPlanAcceptType1 | None | Unset):
        if_none_match (None | str | Unset):
        accept_encoding (None | str | Unset):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Response[Any | Plan | Problem]
    """

    kwargs = _get_kwargs(
        id=id,
        accept=accept,
        if_none_match=if_none_match,
        accept_encoding=accept_encoding,
    )

    response = await client.get_async_httpx_client().request(**kwargs)

    return _build_response(client=client, response=response)


async def asyncio(
    id: str,
    *,
    client: AuthenticatedClient,
    accept: GetPlanAcceptType1 | None | Unset = UNSET,
    if_none_match: None | str | Unset = UNSET,
    accept_encoding: None | str | Unset = UNSET,
) -> Any | Plan | Problem | None:
    """The plan of a succeeded job.

    Args:
        id (str):
        accept (GetPlanAcceptType1 | None | Unset):
        if_none_match (None | str | Unset):
        accept_encoding (None | str | Unset):

    Raises:
        errors.UnexpectedStatus: If the server returns an undocumented status code and Client.raise_on_unexpected_status is True.
        httpx.TimeoutException: If the request takes longer than Client.timeout.

    Returns:
        Any | Plan | Problem
    """

    return (
        await asyncio_detailed(
            id=id,
            client=client,
            accept=accept,
            if_none_match=if_none_match,
            accept_encoding=accept_encoding,
        )
    ).parsed
